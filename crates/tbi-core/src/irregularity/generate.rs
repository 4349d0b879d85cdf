//! Building irregularity profiles: random by spectral representation (seed 002 Eqs. 2–3),
//! perfectly smooth, or from measured samples.

use std::f64::consts::PI;

use rand_chacha::rand_core::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::band::WavelengthBand;
use super::error::{require_finite, require_positive, IrregularityError};
use super::profile::{GridSamples, IrregularityProfile, ProfileMetadata, SpectralMetadata};
use super::psd::{IrregularityComponent, TrackPsd};
use super::series::SpectralSeries;

/// The spectra a random profile is generated from.
///
/// The rails follow seed 002 Eq. 3: `η_right = r_V + r_C/2`, `η_left = r_V − r_C/2`
/// (both rails equal `r_V` without a cross-level spectrum).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackSpectra {
    /// PSD of the vertical profile r_V (component `Vertical`).
    pub vertical: TrackPsd,
    /// PSD of the cross-level r_C = η_right − η_left (component `CrossLevel`), if any.
    pub cross_level: Option<TrackPsd>,
    /// PSD of the lateral alignment (component `Alignment`), if any.
    pub alignment: Option<TrackPsd>,
}

/// The names [`TrackSpectra::from_name`] accepts (case-insensitive).
pub const SPECTRUM_NAMES: [&str; 9] = [
    "claus-schiehlen",
    "german-low",
    "german-high",
    "aar-1",
    "aar-2",
    "aar-3",
    "aar-4",
    "aar-5",
    "aar-6",
];

impl TrackSpectra {
    /// The spectra called `name` (one of [`SPECTRUM_NAMES`], case-insensitive, surrounding
    /// blanks ignored).
    ///
    /// # Errors
    /// `UnknownSpectrum` for any other name.
    pub fn from_name(name: &str) -> Result<Self, IrregularityError> {
        let key = name.trim().to_ascii_lowercase();
        match key.as_str() {
            "claus-schiehlen" => Ok(Self::claus_schiehlen()),
            "german-low" => Ok(Self::german_low()),
            "german-high" => Ok(Self::german_high()),
            _ => match key.strip_prefix("aar-").map(str::parse::<u8>) {
                Some(Ok(class)) => Self::aar(class),
                _ => Err(IrregularityError::UnknownSpectrum {
                    name: name.to_string(),
                }),
            },
        }
    }

    /// Claus–Schiehlen vertical profile and cross-level, seed 002 parameters (no alignment).
    pub fn claus_schiehlen() -> Self {
        Self::pair(TrackPsd::claus_schiehlen)
    }

    /// German low-disturbance vertical profile, cross-level and alignment.
    pub fn german_low() -> Self {
        Self::triple(TrackPsd::german_low)
    }

    /// German high-disturbance vertical profile, cross-level and alignment.
    pub fn german_high() -> Self {
        Self::triple(TrackPsd::german_high)
    }

    /// AAR track class `class` (1–6): vertical profile, cross-level and alignment.
    ///
    /// # Errors
    /// `InvalidParameter` unless `1 <= class <= 6`.
    pub fn aar(class: u8) -> Result<Self, IrregularityError> {
        Ok(Self {
            vertical: TrackPsd::aar(class, IrregularityComponent::Vertical)?,
            cross_level: Some(TrackPsd::aar(class, IrregularityComponent::CrossLevel)?),
            alignment: Some(TrackPsd::aar(class, IrregularityComponent::Alignment)?),
        })
    }

    // Invariant of the code, not of input: the families passed here are constants of this file
    // and support every component, so `make` cannot fail.
    #[allow(clippy::expect_used)]
    fn pair(make: fn(IrregularityComponent) -> Result<TrackPsd, IrregularityError>) -> Self {
        Self {
            vertical: make(IrregularityComponent::Vertical).expect("vertical PSD"),
            cross_level: Some(make(IrregularityComponent::CrossLevel).expect("cross-level PSD")),
            alignment: None,
        }
    }

    // As for `pair`: constant families that support the alignment component.
    #[allow(clippy::expect_used)]
    fn triple(make: fn(IrregularityComponent) -> Result<TrackPsd, IrregularityError>) -> Self {
        Self {
            alignment: Some(make(IrregularityComponent::Alignment).expect("alignment PSD")),
            ..Self::pair(make)
        }
    }

    fn validate(&self) -> Result<(), IrregularityError> {
        let check = |slot, psd: &TrackPsd, expected| {
            if psd.component() == expected {
                Ok(())
            } else {
                Err(IrregularityError::ComponentMismatch {
                    slot,
                    expected,
                    found: psd.component(),
                })
            }
        };
        check("vertical", &self.vertical, IrregularityComponent::Vertical)?;
        if let Some(c) = &self.cross_level {
            check("cross_level", c, IrregularityComponent::CrossLevel)?;
        }
        if let Some(a) = &self.alignment {
            check("alignment", a, IrregularityComponent::Alignment)?;
        }
        Ok(())
    }
}

/// Options of [`spectral_profile`]. Build with [`SpectralProfileOptions::new`] and
/// override fields as needed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectralProfileOptions {
    /// First x covered (m). The train's first axle starts here, before the bridge.
    pub x_start: f64,
    /// Last x covered (m), > `x_start`.
    pub x_end: f64,
    /// Seed of the random phases; part of the profile's metadata.
    pub seed: u64,
    /// Wavelength band (default 3–25 m, EN 13848-5 D1, as seed 002).
    pub band: WavelengthBand,
    /// Number of harmonics N per component (default [`Self::DEFAULT_HARMONICS`]).
    pub harmonics: usize,
    /// Spacing of the interpolation grid (m), at most `band.min_wavelength() / 4`
    /// (default [`Self::DEFAULT_GRID_SPACING`]).
    pub grid_spacing: f64,
}

impl SpectralProfileOptions {
    /// Default N = 1000: ΔΩ = 1.84·10⁻³ rad/m in the D1 band, so the profile repeats only
    /// after 2π/ΔΩ = 3.41 km (longer than a bridge plus a 400 m train and run-in), and the
    /// midpoint sum `Σ G(Ω_n)ΔΩ` equals the band integral to < 10⁻⁵ relative (7.3·10⁻⁶ for
    /// the Claus–Schiehlen vertical profile). More
    /// harmonics cost generation time only, not evaluation time (the grid is fixed).
    pub const DEFAULT_HARMONICS: usize = 1000;
    /// Default grid spacing 0.25 m: 12 nodes per 3 m wavelength; quintic Hermite value
    /// error ≤ 4.5·10⁻⁷ of a harmonic's amplitude (measured errors in docs/irregularity.md).
    pub const DEFAULT_GRID_SPACING: f64 = 0.25;
    /// Upper limit on the grid size, to turn an absurd request into an error, not an
    /// out-of-memory abort (2·10⁷ nodes ≈ 1 GB for two rails and alignment).
    pub const MAX_GRID_NODES: usize = 20_000_000;
    /// Upper limit on N: 10⁶ harmonics (ΔΩ of 10⁻⁶ rad/m, a repetition length of thousands of
    /// km) is far beyond any need, and keeps the phases of each component at 8 MB.
    pub const MAX_HARMONICS: usize = 1_000_000;
    /// Upper limit on N × grid nodes, the number of cosine terms summed per component
    /// (10⁸: a 9 km profile on the default grid with the fewest harmonics that do not repeat
    /// in the D1 band). Generation time grows with it, seconds at the limit, so more is
    /// refused rather than run for minutes.
    pub const MAX_TERMS: f64 = 1e8;

    /// Options over `[x_start, x_end]` with the given seed and all defaults.
    pub fn new(x_start: f64, x_end: f64, seed: u64) -> Self {
        Self {
            x_start,
            x_end,
            seed,
            band: WavelengthBand::default(),
            harmonics: Self::DEFAULT_HARMONICS,
            grid_spacing: Self::DEFAULT_GRID_SPACING,
        }
    }

    /// Number of grid nodes covering `[x_start, x_end]` (the last node is ≥ `x_end`).
    fn validate(&self) -> Result<usize, IrregularityError> {
        require_finite("x_start", self.x_start)?;
        require_finite("x_end", self.x_end)?;
        if self.x_end <= self.x_start {
            return Err(IrregularityError::InvalidParameter {
                name: "x_end",
                value: self.x_end,
                reason: format!("must be greater than x_start = {} m", self.x_start),
            });
        }
        if self.harmonics == 0 {
            return Err(IrregularityError::InvalidParameter {
                name: "harmonics",
                value: 0.0,
                reason: "need at least one harmonic".to_string(),
            });
        }
        if self.harmonics > Self::MAX_HARMONICS {
            return Err(IrregularityError::InvalidParameter {
                name: "harmonics",
                value: self.harmonics as f64,
                reason: format!("exceeds the limit of {} harmonics", Self::MAX_HARMONICS),
            });
        }
        require_positive("grid_spacing", self.grid_spacing)?;
        let max_spacing = self.band.min_wavelength() / 4.0;
        if self.grid_spacing > max_spacing {
            return Err(IrregularityError::InvalidParameter {
                name: "grid_spacing",
                value: self.grid_spacing,
                reason: format!(
                    "must be at most a quarter of the shortest wavelength ({max_spacing} m)"
                ),
            });
        }
        let length = self.x_end - self.x_start;
        let delta_omega =
            (self.band.omega_upper() - self.band.omega_lower()) / self.harmonics as f64;
        let repetition = 2.0 * PI / delta_omega;
        if length > repetition {
            return Err(IrregularityError::InvalidParameter {
                name: "harmonics",
                value: self.harmonics as f64,
                reason: format!(
                    "the profile would repeat after 2π/ΔΩ = {repetition:.1} m, shorter than \
                     x_end − x_start = {length:.1} m; use at least {} harmonics",
                    (length * (self.band.omega_upper() - self.band.omega_lower()) / (2.0 * PI))
                        .ceil()
                ),
            });
        }
        let intervals = (length / self.grid_spacing).ceil();
        if intervals + 1.0 > Self::MAX_GRID_NODES as f64 {
            return Err(IrregularityError::InvalidParameter {
                name: "grid_spacing",
                value: self.grid_spacing,
                reason: format!(
                    "{intervals} grid intervals exceed the limit of {} nodes",
                    Self::MAX_GRID_NODES
                ),
            });
        }
        let nodes = (intervals as usize + 1).max(2);
        let terms = nodes as f64 * self.harmonics as f64;
        if terms > Self::MAX_TERMS {
            return Err(IrregularityError::InvalidParameter {
                name: "harmonics",
                value: self.harmonics as f64,
                reason: format!(
                    "{} harmonics on {nodes} grid nodes are {terms:.3e} terms to sum, more than \
                     the limit of {:.0e}: use fewer harmonics or a coarser grid_spacing",
                    self.harmonics,
                    Self::MAX_TERMS
                ),
            });
        }
        Ok(nodes)
    }
}

/// Random-number stream of each component, so that adding a component never changes
/// the phases of another.
const VERTICAL_STREAM: u64 = 0;
const CROSS_LEVEL_STREAM: u64 = 1;
const ALIGNMENT_STREAM: u64 = 2;

/// Phases β_n uniform in [0, 2π) (seed 002 Eq. 2) from ChaCha8 seeded by `seed`, on
/// stream `stream`. ChaCha8Rng output is value-stable across platforms and releases,
/// so a (seed, stream) pair always gives the same phases.
pub fn random_phases(seed: u64, stream: u64, count: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    // 53 random mantissa bits → uniform on [0, 1).
    let unit = 1.0 / (1u64 << 53) as f64;
    (0..count)
        .map(|_| 2.0 * PI * ((rng.next_u64() >> 11) as f64 * unit))
        .collect()
}

fn series(
    psd: &TrackPsd,
    options: &SpectralProfileOptions,
    stream: u64,
) -> Result<SpectralSeries, IrregularityError> {
    let phases = random_phases(options.seed, stream, options.harmonics);
    SpectralSeries::new(psd, &options.band, phases)
}

/// Random irregularity profile by spectral representation (seed 002 Eqs. 2 and 3).
///
/// `r_V` and `r_C` (and the alignment) are cosine sums over `options.band` with N
/// harmonics and independent seeded random phases; the rails are
/// `η_right = r_V + r_C/2`, `η_left = r_V − r_C/2`. The sums and their exact x-derivatives
/// are sampled on a uniform grid from `x_start` (spacing `grid_spacing`, last node ≥
/// `x_end`) and interpolated by quintic Hermite polynomials. Phases refer to absolute x,
/// so the same seed gives the same profile on overlapping ranges.
///
/// # Errors
/// `InvalidParameter` for a non-finite or empty x-range, N = 0, a grid spacing ≤ 0 or
/// coarser than a quarter of the shortest wavelength, a range longer than the repetition
/// length 2π/ΔΩ, a grid of more than [`SpectralProfileOptions::MAX_GRID_NODES`] nodes, more
/// than [`SpectralProfileOptions::MAX_HARMONICS`] harmonics or more than
/// [`SpectralProfileOptions::MAX_TERMS`] harmonics × nodes;
/// `ComponentMismatch` if a spectrum sits in the wrong slot of `spectra`.
pub fn spectral_profile(
    spectra: &TrackSpectra,
    options: &SpectralProfileOptions,
) -> Result<IrregularityProfile, IrregularityError> {
    spectra.validate()?;
    let nodes = options.validate()?;
    let (x0, h) = (options.x_start, options.grid_spacing);

    let vertical = series(&spectra.vertical, options, VERTICAL_STREAM)?;
    let cross_level = spectra
        .cross_level
        .as_ref()
        .map(|psd| series(psd, options, CROSS_LEVEL_STREAM))
        .transpose()?;
    let alignment = spectra
        .alignment
        .as_ref()
        .map(|psd| series(psd, options, ALIGNMENT_STREAM))
        .transpose()?;

    // Seed 002 Eq. 3: right (r1) = r_V + r_C/2, left (r2) = r_V − r_C/2.
    let mut right = GridSamples::zeros(nodes);
    vertical.add_to_grid(
        x0,
        h,
        &mut right.values,
        &mut right.slopes,
        &mut right.curvatures,
        1.0,
    );
    let mut left = right.clone();
    if let Some(c) = &cross_level {
        c.add_to_grid(
            x0,
            h,
            &mut right.values,
            &mut right.slopes,
            &mut right.curvatures,
            0.5,
        );
        c.add_to_grid(
            x0,
            h,
            &mut left.values,
            &mut left.slopes,
            &mut left.curvatures,
            -0.5,
        );
    }
    let alignment_grid = alignment.as_ref().map(|a| {
        let mut g = GridSamples::zeros(nodes);
        a.add_to_grid(x0, h, &mut g.values, &mut g.slopes, &mut g.curvatures, 1.0);
        g
    });

    let metadata = ProfileMetadata::Spectral(Box::new(SpectralMetadata {
        seed: options.seed,
        harmonics: options.harmonics,
        band: options.band,
        grid_spacing: h,
        vertical_psd: spectra.vertical,
        cross_level_psd: spectra.cross_level,
        alignment_psd: spectra.alignment,
        vertical,
        cross_level,
        alignment,
    }));
    Ok(IrregularityProfile::from_grid(
        x0,
        h,
        right,
        left,
        alignment_grid,
        metadata,
    ))
}

/// A perfectly smooth track (η ≡ 0 on both rails, no alignment).
pub fn zero_profile() -> IrregularityProfile {
    IrregularityProfile::zero()
}

/// Measured rail profiles as arrays: `x` (m) strictly increasing, vertical irregularity of
/// the left and right rail (m, +z up) and optionally the alignment (m, +y) at each `x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasuredSamples<'a> {
    /// Positions along the track (m), finite and strictly increasing, at least 2.
    pub x: &'a [f64],
    /// Vertical irregularity of the left rail (rail 2, y = +b₁), m.
    pub z_left: &'a [f64],
    /// Vertical irregularity of the right rail (rail 1, y = −b₁), m.
    pub z_right: &'a [f64],
    /// Lateral alignment (m), if measured.
    pub alignment: Option<&'a [f64]>,
}

fn check_finite(field: &'static str, values: &[f64]) -> Result<(), IrregularityError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(IrregularityError::InvalidSample {
            field,
            index,
            value: values[index],
            reason: "must be finite".to_string(),
        }),
        None => Ok(()),
    }
}

fn check_length(
    field: &'static str,
    values: &[f64],
    expected: usize,
) -> Result<(), IrregularityError> {
    if values.len() == expected {
        Ok(())
    } else {
        Err(IrregularityError::LengthMismatch {
            field,
            expected,
            found: values.len(),
        })
    }
}

/// Deterministic profile from measured samples, interpolated by natural cubic splines
/// (C²: η, η', η'' continuous). Defined on `[x[0], x[last]]`.
///
/// # Errors
/// `InvalidParameter` for fewer than 2 samples; `LengthMismatch` if an array differs in
/// length from `x`; `InvalidSample` for a non-finite value or an `x` that does not
/// strictly increase (the message names the array and the index).
pub fn measured_profile(
    samples: &MeasuredSamples<'_>,
) -> Result<IrregularityProfile, IrregularityError> {
    let n = samples.x.len();
    if n < 2 {
        return Err(IrregularityError::InvalidParameter {
            name: "x",
            value: n as f64,
            reason: "a measured profile needs at least 2 samples".to_string(),
        });
    }
    check_length("z_left", samples.z_left, n)?;
    check_length("z_right", samples.z_right, n)?;
    if let Some(a) = samples.alignment {
        check_length("alignment", a, n)?;
    }
    check_finite("x", samples.x)?;
    check_finite("z_left", samples.z_left)?;
    check_finite("z_right", samples.z_right)?;
    if let Some(a) = samples.alignment {
        check_finite("alignment", a)?;
    }
    if let Some(i) = samples.x.windows(2).position(|w| w[1] <= w[0]) {
        return Err(IrregularityError::InvalidSample {
            field: "x",
            index: i + 1,
            value: samples.x[i + 1],
            reason: format!("x must strictly increase (previous value {})", samples.x[i]),
        });
    }
    Ok(IrregularityProfile::from_splines(
        samples.x.to_vec(),
        samples.z_right.to_vec(),
        samples.z_left.to_vec(),
        samples.alignment.map(<[f64]>::to_vec),
    ))
}

#[cfg(test)]
mod name_tests {
    use super::*;

    #[test]
    fn every_listed_spectrum_name_parses_and_others_are_refused() {
        for name in SPECTRUM_NAMES {
            assert!(TrackSpectra::from_name(name).is_ok(), "{name}");
        }
        assert_eq!(
            TrackSpectra::from_name(" German-Low ").unwrap(),
            TrackSpectra::german_low()
        );
        assert_eq!(
            TrackSpectra::from_name("aar-4").unwrap(),
            TrackSpectra::aar(4).unwrap()
        );
        for bad in ["aar-7", "aar-x", "fft", ""] {
            assert!(TrackSpectra::from_name(bad).is_err(), "{bad}");
        }
        let err = TrackSpectra::from_name("fft").unwrap_err();
        assert!(
            err.to_string().contains("expected one of claus-schiehlen"),
            "{err}"
        );
    }
}

#[cfg(test)]
mod limit_tests {
    use super::*;

    fn error_of(opts: &SpectralProfileOptions) -> String {
        spectral_profile(&TrackSpectra::german_low(), opts)
            .unwrap_err()
            .to_string()
    }

    /// Found by fuzzing: `usize::MAX` harmonics overflowed the phase vector's capacity (a
    /// panic), and large counts aborted on allocation.
    #[test]
    fn absurd_harmonic_counts_are_refused_before_allocating() {
        let mut opts = SpectralProfileOptions::new(0.0, 100.0, 1);
        for n in [usize::MAX, SpectralProfileOptions::MAX_HARMONICS + 1] {
            opts.harmonics = n;
            let e = error_of(&opts);
            assert!(e.contains("harmonics") && e.contains("limit"), "{e}");
        }
    }

    #[test]
    fn harmonics_times_nodes_beyond_the_limit_is_refused_with_the_count() {
        // 10⁶ harmonics on 40 001 nodes: 4·10¹⁰ terms.
        let mut opts = SpectralProfileOptions::new(0.0, 10_000.0, 1);
        opts.harmonics = SpectralProfileOptions::MAX_HARMONICS;
        let e = error_of(&opts);
        assert!(e.contains("4.000e10 terms") && e.contains("coarser"), "{e}");
    }
}
