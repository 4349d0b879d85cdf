//! The native mode-file reader and what is built from a file that reads: every rail set as a
//! rail line, every set as output points, the modal bridge of the rail lines. Any input must
//! end in `Ok` or an `Err`; a panic, an abort (allocation failure) or a time-out is a finding.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use tbi_core::modal::{ModalBridge, ModeFile, OutputPoints, RailLine, SetKind};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(file) = ModeFile::parse(text, Path::new("fuzz.modes")) else {
        return;
    };
    let mut rails = Vec::new();
    for set in &file.sets {
        let _ = OutputPoints::from_mode_file(&file, &set.name);
        if set.kind == SetKind::Rail {
            for use_rotations in [false, true] {
                if let Ok(line) = RailLine::from_mode_file(&file, &set.name, use_rotations) {
                    for x in [
                        line.x_start(),
                        0.5 * (line.x_start() + line.x_end()),
                        line.x_end(),
                    ] {
                        let _ = line.shape_at(x);
                        let _ = line.slope_at(x);
                    }
                    rails.push(line);
                }
            }
        }
    }
    let damping: Vec<f64> = file.damping.iter().map(|z| z.unwrap_or(0.01)).collect();
    let _ = ModalBridge::new(file.frequencies_hz.clone(), damping, rails);
});
