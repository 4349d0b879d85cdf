//! The measured irregularity profile (natural cubic splines through samples read from a
//! profile file) and its evaluation: samples and evaluation points are any f64 bit patterns.
#![no_main]

use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use tbi_core::irregularity::{measured_profile, MeasuredSamples};

fn floats(u: &mut Unstructured<'_>, n: usize) -> Result<Vec<f64>> {
    (0..n).map(|_| u.arbitrary::<f64>()).collect()
}

fn run(u: &mut Unstructured<'_>) -> Result<()> {
    let n = u.int_in_range(0..=64usize)?;
    // Mostly equal lengths (the interesting case), sometimes not.
    let m = if u.ratio(1, 8)? {
        u.int_in_range(0..=64usize)?
    } else {
        n
    };
    let increasing = u.arbitrary::<bool>()?;
    let mut x = floats(u, n)?;
    if increasing {
        x.sort_by(f64::total_cmp);
    }
    let (z_left, z_right) = (floats(u, m)?, floats(u, n)?);
    let alignment = if u.arbitrary::<bool>()? {
        Some(floats(u, n)?)
    } else {
        None
    };
    let samples = MeasuredSamples {
        x: &x,
        z_left: &z_left,
        z_right: &z_right,
        alignment: alignment.as_deref(),
    };
    if let Ok(profile) = measured_profile(&samples) {
        let (a, b) = profile.x_range();
        for x in [
            a,
            b,
            0.5 * (a + b),
            u.arbitrary::<f64>()?,
            u.arbitrary::<f64>()?,
        ] {
            let _ = profile.wheelset(x);
        }
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = run(&mut Unstructured::new(data));
});
