//! SCENARIO.json: parse and validate any bytes; an error is fine, a panic is not.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(sc) = spaceframe::scenario::Scenario::parse(text) {
            // What parses also survives the budget estimate.
            let res = spaceframe::pipeline::Level::Review.resolution(&sc);
            let _ = spaceframe::budget::estimate(&sc, res);
        }
    }
});
