//! Findings of the `csv_log` fuzz target (`fuzz/`, docs/robustness.md §2), replayed.

use ucm_ident::{ExcitationLog, IdentError, IdentOptions, IdentifiedModel, identify_log};

/// The per-joint fit (`coupled = false`) and the coupled one of a fuzz input, as the
/// `csv_log` target runs them.
fn fits(text: &str) -> [(bool, Result<IdentifiedModel, IdentError>); 2] {
    let log = ExcitationLog::from_csv_str(text).unwrap();
    [false, true].map(|coupled| {
        let options = IdentOptions {
            coupled_inertia: coupled,
            ..IdentOptions::default()
        };
        (coupled, identify_log(&log, None, &options))
    })
}

/// `csv_log` finding 1: a 2-joint log whose coupled fit has a (barely) positive smallest
/// eigenvalue but fails the Cholesky test of `IdentifiedModel::load`; `identify_log`
/// returned it (`ucm identify --coupled` would have saved a model that does not load). Now
/// every model identification returns validates and reloads, or identification fails.
#[test]
fn coupled_fit_that_would_not_load_is_an_error() {
    for (_, result) in fits(include_str!("fuzz/csv_log_coupled_not_spd.csv")) {
        match result {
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
    for (coupled, result) in fits(include_str!("fuzz/csv_log_json_null.csv")) {
        if let Ok(model) = result {
            model.validate().unwrap();
            let json = model.to_json();
            if let Err(e) = IdentifiedModel::from_json(&json) {
                let line = json.lines().nth(65).unwrap_or("");
                panic!("coupled={coupled}: {e}; line 66: {line}");
            }
        }
    }
}

/// `csv_log` finding 3 (fuzz run of 2026-12-16 16:47, after the fix of finding 2): a 2-joint
/// log whose per-joint fit has estimates near 1e224, standard deviations and residuals that
/// overflow; serde_json wrote them as `null` and the model did not reload. `validate` now
/// checks every number of the model and its fit report (standard deviations may be `+∞`,
/// saved as `"inf"`), so this fit is refused with an error that names the overflowing
/// number, and identification returns only models that reload.
#[test]
fn overflowing_fit_is_refused_by_name() {
    for (coupled, result) in fits(include_str!("fuzz/csv_log_json_null_3.csv")) {
        match result {
            Ok(model) => {
                model.validate().unwrap();
                IdentifiedModel::from_json(&model.to_json())
                    .unwrap_or_else(|e| panic!("coupled={coupled}: {e}"));
            }
            Err(e) if !coupled => {
                assert!(e.to_string().contains("residual_rms is not finite"), "{e}")
            }
            Err(e) => assert!(e.to_string().contains("not positive"), "{e}"),
        }
    }
}

/// A standard deviation of `+∞` (a parameter the log does not identify) is saved as
/// `"inf"` and reloads; NaN is refused by `validate`.
#[test]
fn infinite_standard_deviation_round_trips() {
    let text = include_str!("fuzz/csv_log_json_null.csv");
    let log = ExcitationLog::from_csv_str(text).unwrap();
    let model = identify_log(&log, None, &IdentOptions::default()).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&model.to_json()).unwrap();
    let std = &mut json["kind"]["PerJoint"]["joints"][0]["inertia"]["std"];
    assert!(std.is_number(), "{std}");
    *std = serde_json::Value::String("inf".into());
    let back = IdentifiedModel::from_json(&json.to_string()).unwrap();
    back.validate().unwrap();
    let ucm_ident::ModelKind::PerJoint { joints, .. } = &back.kind else {
        panic!("per-joint model expected")
    };
    assert_eq!(joints[0].inertia.std, f64::INFINITY);
    assert!(back.to_json().contains("\"std\": \"inf\""));
    json["kind"]["PerJoint"]["joints"][0]["inertia"]["std"] = "nan".into();
    let json = json.to_string();
    let err = IdentifiedModel::from_json(&json).and_then(|m| m.validate().map(|_| m));
    assert!(err.is_err(), "a NaN standard deviation must be refused");
}
