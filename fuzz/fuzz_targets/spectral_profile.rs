//! The spectral irregularity profile of a scenario's [irregularity] table: spectrum, extent,
//! band, harmonics and grid spacing as a scenario may give them, any f64 bit patterns.
#![no_main]

use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use tbi_core::irregularity::{
    spectral_profile, SpectralProfileOptions, TrackSpectra, WavelengthBand,
};

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    let spectra = match u.int_in_range(0..=3u8)? {
        0 => TrackSpectra::claus_schiehlen(),
        1 => TrackSpectra::german_low(),
        2 => TrackSpectra::german_high(),
        _ => match TrackSpectra::aar(u.arbitrary()?) {
            Ok(s) => s,
            Err(_) => return Ok(()),
        },
    };
    let mut opts = SpectralProfileOptions::new(u.arbitrary()?, u.arbitrary()?, u.arbitrary()?);
    let Ok(band) = WavelengthBand::new(u.arbitrary()?, u.arbitrary()?) else {
        return Ok(());
    };
    opts.band = band;
    opts.harmonics = u.arbitrary()?;
    opts.grid_spacing = u.arbitrary()?;
    if let Ok(profile) = spectral_profile(&spectra, &opts) {
        let (a, b) = profile.x_range();
        for x in [a, b, 0.5 * (a + b), u.arbitrary::<f64>()?] {
            let _ = profile.wheelset(x);
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
