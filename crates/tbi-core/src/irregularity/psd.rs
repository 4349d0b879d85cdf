//! Power spectral densities (PSDs) of track irregularities.
//!
//! # Convention
//!
//! [`TrackPsd::psd`] returns the **one-sided** PSD `G(Ω)` in **m²/(rad/m)** of the
//! spatial angular frequency (wavenumber) `Ω` in **rad/m** (Ω = 2π/λ), normalised so that
//! the variance of the irregularity is
//!
//! ```text
//! σ² = ∫₀^∞ G(Ω) dΩ,        σ²_band = ∫_{Ω_L}^{Ω_U} G(Ω) dΩ
//! ```
//!
//! and a profile with this PSD is synthesised as `r(x) = Σ √(2 G(Ω_n) ΔΩ) cos(Ω_n x − β_n)`
//! (see [`super::generate`]). Each published spectrum is converted to this convention by a
//! constant factor, [`TrackPsd::to_one_sided_factor`]:
//!
//! | family | published in | factor to `G` | why |
//! |---|---|---|---|
//! | Claus–Schiehlen (seed 002 Eq. 1) | m²/(rad/m) | 1/π | seed 002 Eq. 2 synthesises with amplitude √((2/π) S ΔΩ), i.e. σ² = (1/π)∫S dΩ: S is two-sided in the Fourier convention S(Ω) = ∫R(ξ) e^{−iΩξ} dξ |
//! | German low/high (seed 001 Eq. 3) | m²/(rad/m) | 1 | seed 001 states m²/(rad/m) and gives no synthesis formula; taken as one-sided |
//! | AAR classes 1–6 (seed 004 Eqs. 1–3) | cm²/(rad/m) | 10⁻⁴ | roughness A in cm²·rad/m (seed 004 text; its "W/Hz" is a misprint); taken as one-sided |
//!
//! The cross-level PSDs are PSDs of the **height difference between the rails**
//! `r_C = η_right − η_left` in m, which is how seed 002 Eq. 3 uses them
//! (`η_r1 = r_V + r_C/2`, `η_r2 = r_V − r_C/2`). The Claus–Schiehlen and German formulas
//! divide by (l_v/2)² = b₀² with the gauge in metres; strictly that yields a spectrum of a
//! dimensionless cross-level angle. We follow seed 002 literally (the number is used as a
//! height-difference PSD in m²/(rad/m)); see docs/irregularity.md for the alternative reading.
//!
//! All formulas depend on Ω only through Ω², so `psd(−Ω) = psd(Ω)`. The AAR vertical and
//! alignment PSDs are singular at Ω = 0 (they return +∞ there); all others are finite.

use std::f64::consts::PI;
use std::fmt;

use super::band::WavelengthBand;
use super::error::{require_positive, IrregularityError};

/// Which geometric quantity a PSD describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum IrregularityComponent {
    /// Vertical profile (longitudinal level) of the track, m.
    Vertical,
    /// Cross-level: height difference right rail − left rail, m (seed 002 Eq. 3).
    CrossLevel,
    /// Lateral alignment of the track, m.
    Alignment,
    /// Gauge deviation, m.
    Gauge,
}

impl fmt::Display for IrregularityComponent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self {
            Self::Vertical => "vertical profile",
            Self::CrossLevel => "cross-level",
            Self::Alignment => "alignment",
            Self::Gauge => "gauge",
        };
        f.write_str(name)
    }
}

/// Parameters of the Claus & Schiehlen (1998) spectra as used by seed 002 Eq. 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClausSchiehlenParameters {
    /// Roughness factor `A` (m²·rad/m; seed 002 writes "rad m").
    pub roughness: f64,
    /// Truncation frequency `Ω_r` (rad/m).
    pub omega_r: f64,
    /// Truncation frequency `Ω_c` (rad/m).
    pub omega_c: f64,
    /// Truncation frequency `Ω_s` (rad/m).
    pub omega_s: f64,
    /// Distance between the rails `l_v` (m).
    pub rail_distance: f64,
}

impl ClausSchiehlenParameters {
    /// The values of seed 002 Sect. 3.3 (taken from Claus & Schiehlen 1998):
    /// `Ω_r = 0.0206`, `Ω_c = 0.8246`, `Ω_s = 0.4380` rad/m, `A = 0.79305·10⁻⁶`, `l_v = 1.435` m.
    pub fn seed_002() -> Self {
        Self {
            roughness: 0.79305e-6,
            omega_r: 0.0206,
            omega_c: 0.8246,
            omega_s: 0.4380,
            rail_distance: 1.435,
        }
    }

    fn validate(&self) -> Result<(), IrregularityError> {
        require_positive("roughness", self.roughness)?;
        require_positive("omega_r", self.omega_r)?;
        require_positive("omega_c", self.omega_c)?;
        require_positive("omega_s", self.omega_s)?;
        require_positive("rail_distance", self.rail_distance)?;
        Ok(())
    }
}

impl Default for ClausSchiehlenParameters {
    fn default() -> Self {
        Self::seed_002()
    }
}

/// Parameters of the German (ORE/ERRI B176) spectra of seed 001 Eq. 3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GermanParameters {
    /// Roughness constant of the vertical profile and cross-level `A_v` (m²·rad/m).
    pub a_v: f64,
    /// Roughness constant of the alignment `A_a` (m²·rad/m).
    pub a_a: f64,
    /// Roughness constant of the gauge `A_g` (m²·rad/m; `A_s` in seed 001 Eq. 3).
    pub a_g: f64,
    /// Truncation frequency `Ω_r` (rad/m).
    pub omega_r: f64,
    /// Truncation frequency `Ω_c` (rad/m).
    pub omega_c: f64,
    /// Truncation frequency `Ω_s` (rad/m).
    pub omega_s: f64,
    /// Half distance between the rails `b₀` (m), used by the cross-level PSD.
    pub half_gauge: f64,
}

impl GermanParameters {
    /// Low-disturbance spectrum (seed 001 Table 2, with two corrections, see below):
    /// `A_v = 4.032·10⁻⁷`, `A_a = 2.119·10⁻⁷`, `A_g = 5.32·10⁻⁸` m²·rad/m,
    /// `Ω_c = 0.8246`, `Ω_r = 0.0206`, `Ω_s = 0.4380` rad/m, `b₀ = 0.7175` m.
    ///
    /// Seed 001 Table 2 as printed labels the columns `A_g A_v A_a` over the values
    /// `5.32e-8 2.119e-7 4.032e-7` and gives `Ω_c = 0.8264`. The standard low-disturbance set
    /// has `A_v = 4.032e-7` (vertical) and `A_a = 2.119e-7` (alignment), and `Ω_c = 0.8246`
    /// as in seed 002 for the same spectrum family, so the printed labels of `A_v`/`A_a` are
    /// taken as swapped and 0.8264 as a transposition. Seed 001 does not give `b₀`; 0.7175 m
    /// is half of seed 002's `l_v = 1.435` m (DESIGN.md b₁).
    pub fn low_disturbance() -> Self {
        Self {
            a_v: 4.032e-7,
            a_a: 2.119e-7,
            a_g: 5.32e-8,
            omega_r: 0.0206,
            omega_c: 0.8246,
            omega_s: 0.4380,
            half_gauge: 0.7175,
        }
    }

    /// High-disturbance spectrum: `A_v = 1.080·10⁻⁶`, `A_a = 6.125·10⁻⁷`,
    /// `A_g = 1.032·10⁻⁷` m²·rad/m, other parameters as [`Self::low_disturbance`].
    ///
    /// Not in the seeds (seed 001 uses only the low-disturbance set): these are the
    /// ORE/ERRI B176 high-level constants as commonly tabulated in the literature.
    pub fn high_disturbance() -> Self {
        Self {
            a_v: 1.080e-6,
            a_a: 6.125e-7,
            a_g: 1.032e-7,
            ..Self::low_disturbance()
        }
    }

    fn validate(&self) -> Result<(), IrregularityError> {
        require_positive("a_v", self.a_v)?;
        require_positive("a_a", self.a_a)?;
        require_positive("a_g", self.a_g)?;
        require_positive("omega_r", self.omega_r)?;
        require_positive("omega_c", self.omega_c)?;
        require_positive("omega_s", self.omega_s)?;
        require_positive("half_gauge", self.half_gauge)?;
        Ok(())
    }
}

/// Parameters of the AAR (FRA) track-class spectra of seed 004 Eqs. 1–3 and Table 6.
///
/// Roughness constants are in the published unit cm²·rad/m; [`TrackPsd::psd`] converts
/// to m² (factor 10⁻⁴).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AarParameters {
    /// Roughness constant of the vertical profile `A_v` (cm²·rad/m).
    pub a_v: f64,
    /// Roughness constant of the alignment `A_a` (cm²·rad/m).
    pub a_a: f64,
    /// Cut-off frequency `Ω_s` (rad/m).
    pub omega_s: f64,
    /// Cut-off frequency `Ω_c` (rad/m).
    pub omega_c: f64,
    /// Factor `k` (seed 004: between 0.25 and 1.0, usually 0.25).
    pub k: f64,
}

impl AarParameters {
    /// Default factor `k = 0.25` (seed 004, text after Eq. 3).
    pub const DEFAULT_K: f64 = 0.25;

    /// Parameters of AAR track class `class` (1 = worst … 6 = best), seed 004 Table 6,
    /// with `k = 0.25`.
    ///
    /// # Errors
    /// `InvalidParameter` unless `1 <= class <= 6`.
    pub fn class(class: u8) -> Result<Self, IrregularityError> {
        // Seed 004 Table 6, columns Class One … Class Six.
        const A_V: [f64; 6] = [1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339];
        const A_A: [f64; 6] = [3.3634, 1.2107, 0.4128, 0.3027, 0.0762, 0.0339];
        const OMEGA_S: [f64; 6] = [0.6046, 0.9308, 0.8520, 1.1312, 0.8209, 0.4380];
        const OMEGA_C: f64 = 0.8245;
        if !(1..=6).contains(&class) {
            return Err(IrregularityError::InvalidParameter {
                name: "aar_class",
                value: f64::from(class),
                reason: "AAR track classes are 1 (worst) to 6 (best)".to_string(),
            });
        }
        let i = usize::from(class - 1);
        Ok(Self {
            a_v: A_V[i],
            a_a: A_A[i],
            omega_s: OMEGA_S[i],
            omega_c: OMEGA_C,
            k: Self::DEFAULT_K,
        })
    }

    fn validate(&self) -> Result<(), IrregularityError> {
        require_positive("a_v", self.a_v)?;
        require_positive("a_a", self.a_a)?;
        require_positive("omega_s", self.omega_s)?;
        require_positive("omega_c", self.omega_c)?;
        require_positive("k", self.k)?;
        Ok(())
    }
}

/// A spectrum family with its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpectrumFamily {
    /// Claus & Schiehlen (1998), seed 002 Eq. 1: vertical profile and cross-level.
    ClausSchiehlen(ClausSchiehlenParameters),
    /// German low/high-disturbance spectra, seed 001 Eq. 3: all four components.
    German(GermanParameters),
    /// AAR track classes 1–6, seed 004 Eqs. 1–3 and Table 6: all four components.
    Aar(AarParameters),
}

impl SpectrumFamily {
    /// Short name of the family.
    pub fn name(&self) -> &'static str {
        match self {
            Self::ClausSchiehlen(_) => "Claus-Schiehlen",
            Self::German(_) => "German",
            Self::Aar(_) => "AAR",
        }
    }

    fn supports(&self, component: IrregularityComponent) -> bool {
        match self {
            Self::ClausSchiehlen(_) => matches!(
                component,
                IrregularityComponent::Vertical | IrregularityComponent::CrossLevel
            ),
            Self::German(_) | Self::Aar(_) => true,
        }
    }
}

/// One irregularity PSD: a spectrum family, its parameters and the component it describes.
///
/// Built only through validated constructors, so every value of this type evaluates to
/// finite, non-negative numbers for Ω ≠ 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackPsd {
    family: SpectrumFamily,
    component: IrregularityComponent,
}

/// Number of Simpson intervals (in ln Ω) used by [`TrackPsd::band_variance`].
const BAND_INTEGRAL_INTERVALS: usize = 4096;

impl TrackPsd {
    /// Build a PSD from a family with (possibly user-chosen) parameters and a component.
    ///
    /// # Errors
    /// `InvalidParameter` for a non-finite or non-positive parameter;
    /// `UnsupportedComponent` if the family does not define `component`.
    pub fn new(
        family: SpectrumFamily,
        component: IrregularityComponent,
    ) -> Result<Self, IrregularityError> {
        match &family {
            SpectrumFamily::ClausSchiehlen(p) => p.validate()?,
            SpectrumFamily::German(p) => p.validate()?,
            SpectrumFamily::Aar(p) => p.validate()?,
        }
        if !family.supports(component) {
            return Err(IrregularityError::UnsupportedComponent {
                spectrum: family.name(),
                component,
            });
        }
        Ok(Self { family, component })
    }

    /// Claus–Schiehlen spectrum with the seed 002 parameters (vertical or cross-level).
    pub fn claus_schiehlen(component: IrregularityComponent) -> Result<Self, IrregularityError> {
        Self::new(
            SpectrumFamily::ClausSchiehlen(ClausSchiehlenParameters::seed_002()),
            component,
        )
    }

    /// German low-disturbance spectrum ([`GermanParameters::low_disturbance`]).
    pub fn german_low(component: IrregularityComponent) -> Result<Self, IrregularityError> {
        Self::new(
            SpectrumFamily::German(GermanParameters::low_disturbance()),
            component,
        )
    }

    /// German high-disturbance spectrum ([`GermanParameters::high_disturbance`]).
    pub fn german_high(component: IrregularityComponent) -> Result<Self, IrregularityError> {
        Self::new(
            SpectrumFamily::German(GermanParameters::high_disturbance()),
            component,
        )
    }

    /// AAR track class `class` (1–6) with `k = 0.25` ([`AarParameters::class`]).
    pub fn aar(class: u8, component: IrregularityComponent) -> Result<Self, IrregularityError> {
        Self::new(SpectrumFamily::Aar(AarParameters::class(class)?), component)
    }

    /// The spectrum family and its parameters.
    pub fn family(&self) -> &SpectrumFamily {
        &self.family
    }

    /// The component this PSD describes.
    pub fn component(&self) -> IrregularityComponent {
        self.component
    }

    /// Where the formula comes from (seed and equation numbers).
    pub fn source(&self) -> &'static str {
        match self.family {
            SpectrumFamily::ClausSchiehlen(_) => {
                "Claus & Schiehlen (1998) via seed 002 Eq. 1, parameters seed 002 Sect. 3.3"
            }
            SpectrumFamily::German(_) => {
                "German (ORE/ERRI B176) spectra, seed 001 Eq. 3 and Table 2"
            }
            SpectrumFamily::Aar(_) => "AAR/FRA track classes, seed 004 Eqs. 1-3 and Table 6",
        }
    }

    /// Unit of [`Self::published_psd`].
    pub fn published_units(&self) -> &'static str {
        match self.family {
            SpectrumFamily::Aar(_) => "cm^2/(rad/m)",
            _ => "m^2/(rad/m)",
        }
    }

    /// Constant factor from [`Self::published_psd`] to the one-sided `G(Ω)` in m²/(rad/m)
    /// (module docs explain each).
    pub fn to_one_sided_factor(&self) -> f64 {
        match self.family {
            SpectrumFamily::ClausSchiehlen(_) => 1.0 / PI,
            SpectrumFamily::German(_) => 1.0,
            SpectrumFamily::Aar(_) => 1e-4,
        }
    }

    /// The PSD exactly as the source prints it, in [`Self::published_units`], at the
    /// spatial angular frequency `omega` (rad/m).
    pub fn published_psd(&self, omega: f64) -> f64 {
        use IrregularityComponent as C;
        let w2 = omega * omega;
        match (&self.family, self.component) {
            // Seed 002 Eq. 1, S_V.
            (SpectrumFamily::ClausSchiehlen(p), C::Vertical) => {
                let oc2 = p.omega_c * p.omega_c;
                p.roughness * oc2 / ((p.omega_r * p.omega_r + w2) * (oc2 + w2))
            }
            // Seed 002 Eq. 1, S_C.
            (SpectrumFamily::ClausSchiehlen(p), _) => {
                let oc2 = p.omega_c * p.omega_c;
                let half = 0.5 * p.rail_distance;
                p.roughness / (half * half) * oc2 * w2
                    / ((p.omega_r * p.omega_r + w2) * (oc2 + w2) * (p.omega_s * p.omega_s + w2))
            }
            (SpectrumFamily::German(p), component) => {
                let oc2 = p.omega_c * p.omega_c;
                let low_pass = (w2 + p.omega_r * p.omega_r) * (w2 + oc2);
                let band_pass = low_pass * (w2 + p.omega_s * p.omega_s);
                match component {
                    // Seed 001 Eq. 3, S_v.
                    C::Vertical => p.a_v * oc2 / low_pass,
                    // Seed 001 Eq. 3, S_a.
                    C::Alignment => p.a_a * oc2 / low_pass,
                    // Seed 001 Eq. 3, S_c.
                    C::CrossLevel => p.a_v / (p.half_gauge * p.half_gauge) * oc2 * w2 / band_pass,
                    // Seed 001 Eq. 3, S_s.
                    C::Gauge => p.a_g * oc2 * w2 / band_pass,
                }
            }
            (SpectrumFamily::Aar(p), component) => {
                let oc2 = p.omega_c * p.omega_c;
                match component {
                    // Seed 004 Eq. 1.
                    C::Vertical => p.k * p.a_v * oc2 / (w2 * (w2 + oc2)),
                    // Seed 004 Eq. 2.
                    C::Alignment => p.k * p.a_a * oc2 / (w2 * (w2 + oc2)),
                    // Seed 004 Eq. 3 (cross-level and gauge share the formula).
                    C::CrossLevel | C::Gauge => {
                        4.0 * p.k * p.a_v * oc2 / ((w2 + oc2) * (w2 + p.omega_s * p.omega_s))
                    }
                }
            }
        }
    }

    /// One-sided PSD `G(Ω)` in m²/(rad/m) at the spatial angular frequency `omega` (rad/m):
    /// `published_psd(omega) * to_one_sided_factor()`.
    pub fn psd(&self, omega: f64) -> f64 {
        self.published_psd(omega) * self.to_one_sided_factor()
    }

    /// Band variance `∫_{Ω_L}^{Ω_U} G(Ω) dΩ` (m²): composite Simpson rule in ln Ω with
    /// 4096 intervals, which is exact to ~1e-12 relative for these rational spectra on
    /// any band with 0 < Ω_L.
    pub fn band_variance(&self, band: &WavelengthBand) -> f64 {
        let (u0, u1) = (band.omega_lower().ln(), band.omega_upper().ln());
        let n = BAND_INTEGRAL_INTERVALS;
        let h = (u1 - u0) / n as f64;
        // Substitution Ω = e^u, dΩ = Ω du: smooth integrand on a log axis.
        let integrand = |u: f64| {
            let omega = u.exp();
            self.psd(omega) * omega
        };
        let mut sum = integrand(u0) + integrand(u1);
        for i in 1..n {
            let weight = if i % 2 == 1 { 4.0 } else { 2.0 };
            sum += weight * integrand(u0 + i as f64 * h);
        }
        sum * h / 3.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use IrregularityComponent as C;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// Hand calculation of seed 002 Eq. 1 at Ω = 1 rad/m with the Sect. 3.3 parameters:
    /// S_V = 0.79305e-6 · 0.8246² / ((0.0206² + 1)(0.8246² + 1))
    ///     = 0.79305e-6 · 0.67996516 / (1.00042436 · 1.67996516) = 3.208505e-7.
    /// S_C = 0.79305e-6 / 0.7175² · 0.67996516 · 1 / (1.00042436 · 1.67996516 · 1.191844)
    ///     = 5.229251e-7.
    #[test]
    fn claus_schiehlen_matches_hand_calculation() {
        let v = TrackPsd::claus_schiehlen(C::Vertical).unwrap();
        let c = TrackPsd::claus_schiehlen(C::CrossLevel).unwrap();
        assert!(rel(v.published_psd(1.0), 3.208505e-7) < 1e-6);
        assert!(rel(c.published_psd(1.0), 5.229251e-7) < 1e-6);
        // Ω = 0.5: S_V = 0.79305e-6·0.67996516/((0.00042436+0.25)(0.67996516+0.25)) = 2.315496e-6.
        assert!(rel(v.published_psd(0.5), 2.315496e-6) < 1e-6);
        // One-sided value carries the 1/π of seed 002 Eq. 2.
        assert!(rel(v.psd(1.0), 3.208505e-7 / PI) < 1e-6);
    }

    /// German low disturbance at Ω = 1 rad/m:
    /// S_v = 4.032e-7 · 0.67996516 / (1.00042436 · 1.67996516) = 1.631258e-7,
    /// S_a = 2.119e-7 · … = 8.573005e-8, S_c = S_v / 0.7175² / 1.191844 = 2.658639e-7,
    /// S_g = 5.32e-8 · 0.67996516 / (1.00042436 · 1.67996516 · 1.191844) = 1.805903e-8.
    #[test]
    fn german_low_matches_hand_calculation() {
        let cases = [
            (C::Vertical, 1.631258e-7),
            (C::Alignment, 8.573005e-8),
            (C::CrossLevel, 2.658639e-7),
            (C::Gauge, 1.805903e-8),
        ];
        for (component, expected) in cases {
            let psd = TrackPsd::german_low(component).unwrap();
            assert!(
                rel(psd.psd(1.0), expected) < 1e-6,
                "{component}: {}",
                psd.psd(1.0)
            );
        }
        let high = TrackPsd::german_high(C::Vertical).unwrap();
        assert!(rel(high.psd(1.0) / 1.631258e-7, 1.080e-6 / 4.032e-7) < 1e-6);
    }

    /// AAR class 6 at Ω = 1 rad/m, k = 0.25, 0.8245² = 0.67980025:
    /// S_v = 0.25 · 0.0339 · 0.67980025 / (1 · 1.67980025) = 3.429757e-3 cm²/(rad/m),
    /// S_c = 4 · 0.25 · 0.0339 · 0.67980025 / (1.67980025 · 1.191844) = 1.151076e-2 cm²/(rad/m).
    #[test]
    fn aar_matches_hand_calculation_and_converts_cm2() {
        let v = TrackPsd::aar(6, C::Vertical).unwrap();
        assert!(rel(v.published_psd(1.0), 3.429757e-3) < 1e-6);
        assert!(rel(v.psd(1.0), 3.429757e-7) < 1e-6);
        let c = TrackPsd::aar(6, C::CrossLevel).unwrap();
        assert!(rel(c.published_psd(1.0), 1.151076e-2) < 1e-6);
        let g = TrackPsd::aar(6, C::Gauge).unwrap();
        assert_eq!(g.psd(1.0), c.psd(1.0));
        assert_eq!(v.published_units(), "cm^2/(rad/m)");
    }

    #[test]
    fn psd_is_even_and_positive() {
        let psds = [
            TrackPsd::claus_schiehlen(C::CrossLevel).unwrap(),
            TrackPsd::german_high(C::Gauge).unwrap(),
            TrackPsd::aar(3, C::Alignment).unwrap(),
        ];
        for psd in psds {
            for omega in [0.01, 0.3, 1.0, 2.0, 10.0] {
                assert_eq!(psd.psd(omega), psd.psd(-omega));
                assert!(psd.psd(omega) > 0.0 && psd.psd(omega).is_finite());
            }
        }
    }

    /// Closed form of the Claus–Schiehlen vertical band integral by partial fractions:
    /// Ωc²/((Ωr²+Ω²)(Ωc²+Ω²)) = Ωc²/(Ωc²−Ωr²) · [1/(Ωr²+Ω²) − 1/(Ωc²+Ω²)], so
    /// ∫ = A Ωc²/(Ωc²−Ωr²) · [atan(Ω/Ωr)/Ωr − atan(Ω/Ωc)/Ωc].
    #[test]
    fn band_variance_matches_closed_form() {
        let p = ClausSchiehlenParameters::seed_002();
        let antiderivative = |w: f64| {
            let oc2 = p.omega_c * p.omega_c;
            p.roughness * oc2 / (oc2 - p.omega_r * p.omega_r)
                * ((w / p.omega_r).atan() / p.omega_r - (w / p.omega_c).atan() / p.omega_c)
        };
        for band in [
            WavelengthBand::d1(),
            WavelengthBand::new(1.524, 304.8).unwrap(),
        ] {
            let exact =
                (antiderivative(band.omega_upper()) - antiderivative(band.omega_lower())) / PI;
            let numeric = TrackPsd::claus_schiehlen(C::Vertical)
                .unwrap()
                .band_variance(&band);
            assert!(rel(numeric, exact) < 1e-10, "{numeric} vs {exact}");
        }
        // Seed 002 D1 band: σ_V = √(∫S dΩ/π) = 0.7788 mm (hand value from the same closed form).
        let sigma = TrackPsd::claus_schiehlen(C::Vertical)
            .unwrap()
            .band_variance(&WavelengthBand::d1())
            .sqrt();
        assert!(rel(sigma, 0.7788087e-3) < 1e-6, "{sigma}");
    }

    /// Band variances in D1 against an independent computation (scipy.integrate.quad,
    /// relative tolerance 1e-13, of the same published formulas): German high-disturbance
    /// cross-level 2.434350105557769e-6 m², AAR class 1 alignment 2.0264323677510554e-4 m².
    /// Tolerance 1e-9: Simpson in ln Ω with 4096 intervals is converged far below that.
    #[test]
    fn band_variance_matches_independent_quadrature() {
        let band = WavelengthBand::d1();
        let german = TrackPsd::german_high(C::CrossLevel)
            .unwrap()
            .band_variance(&band);
        assert!(rel(german, 2.434350105557769e-6) < 1e-9, "{german:e}");
        let aar = TrackPsd::aar(1, C::Alignment).unwrap().band_variance(&band);
        assert!(rel(aar, 2.0264323677510554e-4) < 1e-9, "{aar:e}");
    }

    /// Class 6 is the smoothest, class 1 the roughest (seed 004 text): the band variance
    /// must decrease strictly from class 1 to class 6 for every component.
    #[test]
    fn aar_class_ordering() {
        let band = WavelengthBand::new(1.524, 304.8).unwrap();
        for component in [C::Vertical, C::Alignment, C::CrossLevel] {
            let variances: Vec<f64> = (1..=6)
                .map(|class| {
                    TrackPsd::aar(class, component)
                        .unwrap()
                        .band_variance(&band)
                })
                .collect();
            for pair in variances.windows(2) {
                assert!(pair[1] < pair[0], "{component}: {variances:?}");
            }
            // And pointwise for the vertical profile and alignment (A decreases, Ω_c fixed).
            if component != C::CrossLevel {
                for omega in [0.05, 0.5, 2.0] {
                    let s1 = TrackPsd::aar(1, component).unwrap().psd(omega);
                    let s6 = TrackPsd::aar(6, component).unwrap().psd(omega);
                    assert!(s6 < s1);
                }
            }
        }
    }

    #[test]
    fn rejects_bad_parameters_and_components() {
        assert!(matches!(
            TrackPsd::claus_schiehlen(C::Alignment),
            Err(IrregularityError::UnsupportedComponent { .. })
        ));
        for class in [0, 7, 255] {
            assert!(matches!(
                TrackPsd::aar(class, C::Vertical),
                Err(IrregularityError::InvalidParameter {
                    name: "aar_class",
                    ..
                })
            ));
        }
        let mut p = GermanParameters::low_disturbance();
        p.omega_c = f64::NAN;
        assert!(matches!(
            TrackPsd::new(SpectrumFamily::German(p), C::Vertical),
            Err(IrregularityError::InvalidParameter {
                name: "omega_c",
                ..
            })
        ));
        let mut a = AarParameters::class(2).unwrap();
        a.k = -0.25;
        assert!(matches!(
            TrackPsd::new(SpectrumFamily::Aar(a), C::Vertical),
            Err(IrregularityError::InvalidParameter { name: "k", .. })
        ));
        let mut cs = ClausSchiehlenParameters::seed_002();
        cs.rail_distance = 0.0;
        assert!(TrackPsd::new(SpectrumFamily::ClausSchiehlen(cs), C::CrossLevel).is_err());
    }
}
