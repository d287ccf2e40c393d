//! The CSV log reader: `ExcitationLog::from_csv_str`; a log it accepts must pass
//! `validate`, survive `to_csv_string` → `from_csv_str` unchanged, and, if small, go through
//! the per-joint identification; a model identification returns must validate and reload
//! from its JSON (no unloadable model is ever produced).
#![no_main]

use libfuzzer_sys::fuzz_target;
use ucm_ident::{ExcitationLog, IdentOptions, IdentifiedModel, identify_log};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(log) = ExcitationLog::from_csv_str(text) else {
        return;
    };
    log.validate().expect("a parsed log validates");
    let again = ExcitationLog::from_csv_str(&log.to_csv_string()).expect("round trip parses");
    assert_eq!(again, log, "round trip changed the log");
    if log.len() <= 400 && log.dof() <= 3 {
        for coupled in [false, true] {
            let options = IdentOptions {
                coupled_inertia: coupled,
                ..IdentOptions::default()
            };
            if let Ok(model) = identify_log(&log, None, &options) {
                model.validate().expect("an identified model validates");
                IdentifiedModel::from_json(&model.to_json()).expect("and reloads");
            }
        }
    }
});
