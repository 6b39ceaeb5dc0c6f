//! NETWORK.json: parse, convert and validate (a few relaxation steps when valid).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(file) = spaceframe::relax::NetworkFile::parse(text) else { return };
    let Ok(net) = file.to_network() else { return };
    if net.nodes.len() > 10_000 || net.bars.len() > 10_000 {
        return;
    }
    let settings = spaceframe::relax::Settings { max_iterations: 5, ..Default::default() };
    let _ = spaceframe::relax::relax(&net, &settings);
});
