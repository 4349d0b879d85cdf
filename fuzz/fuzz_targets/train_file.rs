//! The VBI train-file reader (TOML: conventional, articulated, regular, HSLM-A) and the train
//! built from each entry it reads. Any input must end in `Ok` or an `Err`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tbi_core::coupling::VbiTrain;
use tbi_core::vehicle::data_file::parse_train_file;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(trains) = parse_train_file("fuzz.toml", text) else {
        return;
    };
    for params in &trains {
        if let Ok(train) = VbiTrain::from_params(params) {
            let _ = train.static_axle_loads();
            let _ = train.max_frequency_hz();
        }
    }
});
