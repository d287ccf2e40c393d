//! Findings of the `csv_log` fuzz target (`fuzz/`, docs/robustness.md §2), replayed.

use ucm_ident::{ExcitationLog, IdentOptions, IdentifiedModel, identify_log};

/// `csv_log` finding 1: a 2-joint log whose coupled fit has a (barely) positive smallest
/// eigenvalue but fails the Cholesky test of `IdentifiedModel::load`; `identify_log`
/// returned it (`ucm identify --coupled` would have saved a model that does not load). Now
/// every model identification returns validates and reloads, or identification fails.
#[test]
fn coupled_fit_that_would_not_load_is_an_error() {
    let text = include_str!("fuzz/csv_log_coupled_not_spd.csv");
    let log = ExcitationLog::from_csv_str(text).unwrap();
    for coupled in [false, true] {
        let options = IdentOptions {
            coupled_inertia: coupled,
            ..IdentOptions::default()
        };
        match identify_log(&log, None, &options) {
            Ok(model) => {
                model.validate().unwrap();
                IdentifiedModel::from_json(&model.to_json()).unwrap();
            }
            // A clean error is fine (this log excites joint 1 too little for either fit).
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
}

/// `csv_log` finding 2 (fuzz run of 2026-12-16 on main): an identified model whose JSON did
/// not reload ("invalid type: null, expected f64"): a non-finite number was written as JSON
/// `null`. Every model identification returns must validate and reload from its JSON.
#[test]
fn identified_model_json_always_reloads() {
    let text = include_str!("fuzz/csv_log_json_null.csv");
    let log = ExcitationLog::from_csv_str(text).unwrap();
    for coupled in [false, true] {
        let options = IdentOptions {
            coupled_inertia: coupled,
            ..IdentOptions::default()
        };
        if let Ok(model) = identify_log(&log, None, &options) {
            model.validate().unwrap();
            let json = model.to_json();
            if let Err(e) = IdentifiedModel::from_json(&json) {
                let line = json.lines().nth(65).unwrap_or("");
                panic!("coupled={coupled}: {e}; line 66: {line}");
            }
        }
    }
}
