//! The error type of the crate.

use std::path::PathBuf;

/// Everything that can go wrong reading a log, identifying a model, or loading one.
///
/// Every variant says what is missing or wrong and where (line, column, joint).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IdentError {
    /// A file could not be read or written.
    #[error("cannot access '{}': {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The log file is larger than [`MAX_LOG_BYTES`](crate::log::MAX_LOG_BYTES).
    #[error("'{}' is {size} bytes, larger than the limit of {max} bytes", path.display())]
    LogTooLarge {
        /// The file.
        path: PathBuf,
        /// Its size in bytes.
        size: u64,
        /// The limit.
        max: u64,
    },
    /// A line of the log is longer than [`MAX_LINE_BYTES`](crate::log::MAX_LINE_BYTES).
    #[error("line {line}: {len} bytes, longer than the limit of {max} bytes")]
    LineTooLong {
        /// 1-based line number.
        line: usize,
        /// Its length in bytes.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// The log has no header line.
    #[error("the log is empty: expected a header `t,q0,..,q<n-1>,[qd0,..,]tau0,..,tau<n-1>`")]
    EmptyLog,
    /// A required column is missing from the header.
    #[error(
        "header: missing column `{name}` (header must be `t,q0,..,q<n-1>,[qd0,..,]tau0,..,tau<n-1>`)"
    )]
    MissingColumn {
        /// The missing column's name.
        name: String,
    },
    /// A header column is not one of `t`, `q<i>`, `qd<i>`, `tau<i>`.
    #[error(
        "header: unexpected column `{name}` at position {position} (allowed: t, q<i>, qd<i>, tau<i>)"
    )]
    UnexpectedColumn {
        /// The column's name.
        name: String,
        /// 0-based position in the header.
        position: usize,
    },
    /// A header column appears twice.
    #[error("header: column `{name}` appears twice")]
    DuplicateColumn {
        /// The column's name.
        name: String,
    },
    /// A data line has the wrong number of fields.
    #[error("line {line}: expected {expected} fields, found {found}")]
    WrongFieldCount {
        /// 1-based line number.
        line: usize,
        /// Number of header columns.
        expected: usize,
        /// Fields on this line.
        found: usize,
    },
    /// A field is not a number.
    #[error("line {line}, column `{column}`: `{text}` is not a number")]
    ParseNumber {
        /// 1-based line number.
        line: usize,
        /// The column's name.
        column: String,
        /// The field's text.
        text: String,
    },
    /// A value is NaN or infinite.
    #[error("line {line}, column `{column}`: non-finite value {value}")]
    NonFinite {
        /// 1-based line number (0 for data not read from a file).
        line: usize,
        /// The column's name.
        column: String,
        /// The value.
        value: f64,
    },
    /// Time does not strictly increase.
    #[error("line {line}: time {t} s does not increase (previous sample at {previous} s)")]
    TimeNotIncreasing {
        /// 1-based line number.
        line: usize,
        /// This sample's time, s.
        t: f64,
        /// The previous sample's time, s.
        previous: f64,
    },
    /// The sampling interval varies more than the filter tolerates.
    #[error(
        "sample {index}: interval {dt} s differs from the mean {mean} s by more than {max_jitter} (relative)"
    )]
    NonUniformSampling {
        /// 0-based sample index.
        index: usize,
        /// The interval before this sample, s.
        dt: f64,
        /// Mean interval, s.
        mean: f64,
        /// Tolerated relative deviation.
        max_jitter: f64,
    },
    /// Not enough samples for the requested fit.
    #[error("too few samples: {got}, need at least {need} ({why})")]
    TooFewSamples {
        /// Samples available.
        got: usize,
        /// Samples needed.
        need: usize,
        /// What needs them.
        why: &'static str,
    },
    /// A joint's position range is below the motion threshold: nothing about it can be
    /// identified.
    #[error(
        "joint {joint} ({name}) never moves: position range {range:.3e} is below {min:.3e} (rad or m)"
    )]
    JointNeverMoves {
        /// 0-based joint index.
        joint: usize,
        /// The joint's name (`q<i>` for a per-joint model).
        name: String,
        /// Its position range in the log.
        range: f64,
        /// The threshold (`IdentOptions::min_motion`).
        min: f64,
    },
    /// The log and the chain have different numbers of joints.
    #[error("the log has {log} joints, the chain {base}→{tip} has {chain}")]
    DofMismatch {
        /// Joints in the log.
        log: usize,
        /// Joints in the chain.
        chain: usize,
        /// Chain base link.
        base: String,
        /// Chain tip link.
        tip: String,
    },
    /// The data do not determine some parameters (the regressor is rank deficient).
    #[error(
        "the data do not determine {count} parameter combination(s); condition number {condition:.3e}; the least determined involves: {involved}"
    )]
    RankDeficient {
        /// Number of undetermined directions.
        count: usize,
        /// Condition number of the column-scaled regressor.
        condition: f64,
        /// Names of the parameters with the largest weight in the worst direction.
        involved: String,
    },
    /// An option is out of range.
    #[error("invalid option `{field}`: {reason}")]
    InvalidOption {
        /// The option's name.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The URDF or chain is invalid.
    #[error("robot model: {0}")]
    Model(#[from] ucm_kinematics::ModelError),
    /// A model file is inconsistent (sizes, non-finite numbers).
    #[error("invalid identified model: {0}")]
    InvalidModel(String),
    /// A model file is not valid JSON of the expected shape.
    #[error("model file '{}': {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// serde_json's error (with line and column).
        #[source]
        source: serde_json::Error,
    },
    /// A model file has another format version.
    #[error("model file format version {found}, this build reads version {supported}")]
    FormatVersion {
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        supported: u32,
    },
    /// The linear-algebra backend failed (SVD did not converge).
    #[error("numerical failure: {0}")]
    Numerical(String),
}
