//! The logged excitation run and its CSV format.
//!
//! ## CSV format
//!
//! One header line, then one line per sample, comma-separated, SI units:
//!
//! ```text
//! t,q0,q1,...,q<n-1>,[qd0,...,qd<n-1>,]tau0,...,tau<n-1>
//! ```
//!
//! * `t`: time, s, strictly increasing, (nearly) uniformly sampled;
//! * `q<i>`: position of joint `i`, rad (revolute) or m (prismatic), as the encoder reads it;
//! * `qd<i>` (optional, all or none): velocity, rad/s or m/s; when absent it is estimated from
//!   `q` by the zero-phase filter of [`crate::filter`];
//! * `tau<i>`: joint torque (N·m) or force (N) applied by the actuator.
//!
//! Columns may come in any order; `n` is the number of `q<i>` columns, and `q<i>`,
//! `tau<i>` must exist for every `i < n`. Blank lines and lines starting with `#` are
//! skipped. Fields are trimmed.

use std::path::Path;

use crate::error::IdentError;

/// Largest log file [`ExcitationLog::from_csv_path`] reads, bytes (512 MiB: about an hour of
/// a 7-joint arm at 1 kHz).
pub const MAX_LOG_BYTES: u64 = 512 * 1024 * 1024;

/// Longest line accepted in a log, bytes (64 KiB; a line of 3 n + 1 numbers needs about
/// 25 bytes per number).
pub const MAX_LINE_BYTES: usize = 64 * 1024;

/// A logged run: per-joint columns of equal length.
#[derive(Clone, Debug, PartialEq)]
pub struct ExcitationLog {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// `q[i][k]`: position of joint `i` at sample `k`, rad or m.
    pub q: Vec<Vec<f64>>,
    /// `qd[i][k]`: measured velocity, rad/s or m/s, if logged.
    pub qd: Option<Vec<Vec<f64>>>,
    /// `tau[i][k]`: actuator torque, N·m or N.
    pub tau: Vec<Vec<f64>>,
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Col {
    T,
    Q(usize),
    Qd(usize),
    Tau(usize),
}

fn parse_header(line: &str) -> Result<(Vec<Col>, Vec<String>, usize, bool), IdentError> {
    let names: Vec<String> = line.split(',').map(|s| s.trim().to_owned()).collect();
    let mut cols = Vec::with_capacity(names.len());
    for (position, name) in names.iter().enumerate() {
        let idx = |prefix: &str| -> Option<usize> {
            let rest = name.strip_prefix(prefix)?;
            if rest.is_empty() || !rest.bytes().all(|b| b.is_ascii_digit()) || rest.len() > 4 {
                return None;
            }
            rest.parse().ok()
        };
        let col = if name == "t" {
            Col::T
        } else if let Some(i) = idx("tau") {
            Col::Tau(i)
        } else if let Some(i) = idx("qd") {
            Col::Qd(i)
        } else if let Some(i) = idx("q") {
            Col::Q(i)
        } else {
            return Err(IdentError::UnexpectedColumn {
                name: name.clone(),
                position,
            });
        };
        if cols.contains(&col) {
            return Err(IdentError::DuplicateColumn { name: name.clone() });
        }
        cols.push(col);
    }
    if !cols.contains(&Col::T) {
        return Err(IdentError::MissingColumn { name: "t".into() });
    }
    let max = |f: &dyn Fn(&Col) -> Option<usize>| cols.iter().filter_map(f).max();
    let nq = max(&|c| {
        if let Col::Q(i) = c {
            Some(*i + 1)
        } else {
            None
        }
    });
    let ntau = max(&|c| {
        if let Col::Tau(i) = c {
            Some(*i + 1)
        } else {
            None
        }
    });
    let nqd = max(&|c| {
        if let Col::Qd(i) = c {
            Some(*i + 1)
        } else {
            None
        }
    });
    let n = nq.or(ntau).or(nqd).unwrap_or(0);
    if n == 0 {
        return Err(IdentError::MissingColumn { name: "q0".into() });
    }
    let n = n.max(ntau.unwrap_or(0)).max(nqd.unwrap_or(0));
    let has_qd = nqd.is_some();
    for i in 0..n {
        for (c, prefix, needed) in [
            (Col::Q(i), "q", true),
            (Col::Tau(i), "tau", true),
            (Col::Qd(i), "qd", has_qd),
        ] {
            if needed && !cols.contains(&c) {
                return Err(IdentError::MissingColumn {
                    name: format!("{prefix}{i}"),
                });
            }
        }
    }
    Ok((cols, names, n, has_qd))
}

impl ExcitationLog {
    /// Number of joints `n`.
    pub fn dof(&self) -> usize {
        self.q.len()
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// `true` if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Reads a log from a CSV file (format in the [module docs](self)): a regular file (a
    /// FIFO or a device such as `/dev/zero` could block or never end) of at most
    /// [`MAX_LOG_BYTES`], lines of at most [`MAX_LINE_BYTES`].
    pub fn from_csv_path(path: impl AsRef<Path>) -> Result<Self, IdentError> {
        let path = path.as_ref();
        let io = |source| IdentError::Io {
            path: path.to_owned(),
            source,
        };
        let meta = std::fs::metadata(path).map_err(io)?;
        if !meta.is_file() {
            return Err(io(std::io::Error::other("not a regular file")));
        }
        if meta.len() > MAX_LOG_BYTES {
            return Err(IdentError::LogTooLarge {
                path: path.to_owned(),
                size: meta.len(),
                max: MAX_LOG_BYTES,
            });
        }
        let mut text = String::new();
        let file = std::fs::File::open(path).map_err(io)?;
        std::io::Read::read_to_string(&mut std::io::Read::take(file, MAX_LOG_BYTES + 1), &mut text)
            .map_err(io)?;
        if text.len() as u64 > MAX_LOG_BYTES {
            return Err(IdentError::LogTooLarge {
                path: path.to_owned(),
                size: text.len() as u64,
                max: MAX_LOG_BYTES,
            });
        }
        Self::from_csv_str(&text)
    }

    /// Parses a log from CSV text (format in the [module docs](self)). Checks line lengths
    /// ([`MAX_LINE_BYTES`]), the header, field counts, numbers, finiteness and that time
    /// increases.
    pub fn from_csv_str(text: &str) -> Result<Self, IdentError> {
        if let Some((i, l)) = text
            .lines()
            .enumerate()
            .find(|(_, l)| l.len() > MAX_LINE_BYTES)
        {
            return Err(IdentError::LineTooLong {
                line: i + 1,
                len: l.len(),
                max: MAX_LINE_BYTES,
            });
        }
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let (_, header) = lines.next().ok_or(IdentError::EmptyLog)?;
        let (cols, names, n, has_qd) = parse_header(header)?;
        let mut log = Self {
            t: Vec::new(),
            q: vec![Vec::new(); n],
            qd: has_qd.then(|| vec![Vec::new(); n]),
            tau: vec![Vec::new(); n],
        };
        for (line, l) in lines {
            let fields: Vec<&str> = l.split(',').collect();
            if fields.len() != cols.len() {
                return Err(IdentError::WrongFieldCount {
                    line,
                    expected: cols.len(),
                    found: fields.len(),
                });
            }
            for ((f, c), name) in fields.iter().zip(&cols).zip(&names) {
                let f = f.trim();
                let v: f64 = f.parse().map_err(|_| IdentError::ParseNumber {
                    line,
                    column: name.clone(),
                    text: f.chars().take(40).collect(),
                })?;
                if !v.is_finite() {
                    return Err(IdentError::NonFinite {
                        line,
                        column: name.clone(),
                        value: v,
                    });
                }
                match *c {
                    Col::T => {
                        if let Some(&prev) = log.t.last()
                            && v <= prev
                        {
                            return Err(IdentError::TimeNotIncreasing {
                                line,
                                t: v,
                                previous: prev,
                            });
                        }
                        log.t.push(v);
                    }
                    Col::Q(i) => log.q[i].push(v),
                    Col::Qd(i) => log.qd.as_mut().expect("has_qd")[i].push(v),
                    Col::Tau(i) => log.tau[i].push(v),
                }
            }
        }
        Ok(log)
    }

    /// Checks that all columns have the same length and finite values, and that time
    /// increases (for logs built in memory rather than parsed).
    pub fn validate(&self) -> Result<(), IdentError> {
        let len = self.t.len();
        let n = self.dof();
        if n == 0 {
            return Err(IdentError::MissingColumn { name: "q0".into() });
        }
        if self.tau.len() != n {
            return Err(IdentError::MissingColumn {
                name: format!("tau{}", self.tau.len().min(n)),
            });
        }
        if let Some(qd) = &self.qd
            && qd.len() != n
        {
            return Err(IdentError::MissingColumn {
                name: format!("qd{}", qd.len().min(n)),
            });
        }
        let check = |name: String, v: &[f64]| -> Result<(), IdentError> {
            if v.len() != len {
                return Err(IdentError::TooFewSamples {
                    got: v.len(),
                    need: len,
                    why: "every column must have as many samples as `t`",
                });
            }
            if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                return Err(IdentError::NonFinite {
                    line: 0,
                    column: format!("{name} (sample {k})"),
                    value: v[k],
                });
            }
            Ok(())
        };
        check("t".into(), &self.t)?;
        for i in 0..n {
            check(format!("q{i}"), &self.q[i])?;
            check(format!("tau{i}"), &self.tau[i])?;
            if let Some(qd) = &self.qd {
                check(format!("qd{i}"), &qd[i])?;
            }
        }
        for k in 1..len {
            if self.t[k] <= self.t[k - 1] {
                return Err(IdentError::TimeNotIncreasing {
                    line: 0,
                    t: self.t[k],
                    previous: self.t[k - 1],
                });
            }
        }
        Ok(())
    }

    /// The log as CSV text with the documented header (velocities included if present).
    pub fn to_csv_string(&self) -> String {
        use std::fmt::Write;
        let n = self.dof();
        let mut s = String::from("t");
        for i in 0..n {
            let _ = write!(s, ",q{i}");
        }
        if self.qd.is_some() {
            for i in 0..n {
                let _ = write!(s, ",qd{i}");
            }
        }
        for i in 0..n {
            let _ = write!(s, ",tau{i}");
        }
        s.push('\n');
        for k in 0..self.len() {
            let _ = write!(s, "{}", self.t[k]);
            for i in 0..n {
                let _ = write!(s, ",{}", self.q[i][k]);
            }
            if let Some(qd) = &self.qd {
                for i in 0..n {
                    let _ = write!(s, ",{}", qd[i][k]);
                }
            }
            for i in 0..n {
                let _ = write!(s, ",{}", self.tau[i][k]);
            }
            s.push('\n');
        }
        s
    }

    /// Writes [`to_csv_string`](Self::to_csv_string) to `path`, atomically (a temporary
    /// file renamed into place: a failed write leaves nothing).
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<(), IdentError> {
        let path = path.as_ref();
        ucm_kinematics::atomic::write_atomic(path, self.to_csv_string().as_bytes()).map_err(
            |source| IdentError::Io {
                path: path.to_owned(),
                source,
            },
        )
    }
}
