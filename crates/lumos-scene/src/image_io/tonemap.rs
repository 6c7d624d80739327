//! Display transforms for 8-bit output (`film.tonemap`, `--tonemap`; issue #22): how radiance
//! above 1 is shown once the exposure is applied, before the sRGB encoding. Float outputs
//! (EXR, PFM, HDR) stay linear and untouched.
//!
//! - `clamp` (the default): each channel clamped to [0, 1];
//! - `reinhard`: x/(1 + x) per channel (Reinhard et al. 2002, as three.js's
//!   `ReinhardToneMapping`);
//! - `aces`: the ACES filmic fit three.js uses (`ACESFilmicToneMapping`: Stephen Hill's fit of
//!   the RRT and sRGB ODT between its input and output matrices, the input scaled by 1/0.6);
//! - `agx`: Troy Sobotka's AgX as three.js implements it (`AgXToneMapping`: to Rec. 2020, the
//!   inset matrix, a log2 encoding over [−12.47393, 4.026069] EV, the 6th-order sigmoid fit, the
//!   outset matrix, the 2.2 power, back to Rec. 709);
//! - `pbr-neutral`: the Khronos PBR Neutral tone mapper as its specification defines it
//!   (KhronosGroup/ToneMapping, PBR_Neutral): colours in [0.08, 0.8] shown as they are less
//!   F₉₀ = 0.04, highlights compressed above K_s = 0.76 and desaturated toward white, no hue
//!   shift.

use lumos_core::response::{mat_apply as mul, mat_inverse, Mat3};

/// A display transform (`film.tonemap` names it as [`Tonemap::name`] does).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Tonemap {
    /// Each channel clamped to [0, 1].
    #[default]
    Clamp,
    /// x/(1 + x) per channel.
    Reinhard,
    /// The ACES filmic fit of three.js.
    Aces,
    /// AgX, as three.js implements it.
    Agx,
    /// The Khronos PBR Neutral tone mapper.
    PbrNeutral,
}

// ACES (three.js `ACESFilmicToneMapping`), its GLSL column-major matrices written as rows.
const ACES_INPUT: Mat3 = [[0.59719, 0.35458, 0.04823], [0.07600, 0.90834, 0.01566], [0.02840, 0.13383, 0.83777]];
const ACES_OUTPUT: Mat3 = [[1.60475, -0.53108, -0.07367], [-0.10208, 1.10813, -0.00605], [-0.00327, -0.07276, 1.07602]];

/// Stephen Hill's fit of the ACES RRT and ODT.
pub fn aces_fit(v: f64) -> f64 {
    (v * (v + 0.0245786) - 0.000090537) / (v * (0.983729 * v + 0.4329510) + 0.238081)
}

// AgX (three.js `AgXToneMapping`), as rows.
const REC2020_TO_SRGB: Mat3 = [[1.6605, -0.5876, -0.0728], [-0.1246, 1.1329, -0.0083], [-0.0182, -0.1006, 1.1187]];
const AGX_INSET: Mat3 = [[0.856627153315983, 0.0951212405381588, 0.0482516061458583], [0.137318972929847, 0.761241990602591, 0.101439036467562], [0.11189821299995, 0.0767994186031903, 0.811302368396859]];
const AGX_OUTSET_INVERSE: Mat3 = [[0.899796955911611, 0.0871996192028351, 0.013003424885555], [0.11142098895748, 0.875575586156966, 0.0130034248855548], [0.11142098895748, 0.0871996192028349, 0.801379391839686]];
const AGX_MIN_EV: f64 = -12.47393;
const AGX_MAX_EV: f64 = 4.026069;

/// The inverses AgX applies: sRGB → Rec. 2020, and its outset matrix.
fn agx_inverses() -> &'static (Mat3, Mat3) {
    static INVERSES: std::sync::OnceLock<(Mat3, Mat3)> = std::sync::OnceLock::new();
    INVERSES.get_or_init(|| {
        let inverse = |m: &Mat3| mat_inverse(m).expect("AgX's matrices are invertible");
        (inverse(&REC2020_TO_SRGB), inverse(&AGX_OUTSET_INVERSE))
    })
}

/// AgX's sigmoid: the 6th-order polynomial fit of its default contrast curve.
pub fn agx_contrast(x: f64) -> f64 {
    let (x2, x4) = (x * x, x * x * x * x);
    15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232
}

/// AgX's log2 encoding of a value, normalised to [0, 1].
pub fn agx_log(v: f64) -> f64 {
    ((v.max(1e-10).log2() - AGX_MIN_EV) / (AGX_MAX_EV - AGX_MIN_EV)).clamp(0.0, 1.0)
}

// Khronos PBR Neutral.
const F90: f64 = 0.04;
const KS: f64 = 0.8 - F90;
const KD: f64 = 0.15;

impl Tonemap {
    /// Every transform, in the order of their names.
    pub const ALL: [Tonemap; 5] = [Tonemap::Clamp, Tonemap::Reinhard, Tonemap::Aces, Tonemap::Agx, Tonemap::PbrNeutral];

    /// The name scene files and `--tonemap` use.
    pub fn name(&self) -> &'static str {
        match self {
            Tonemap::Clamp => "clamp",
            Tonemap::Reinhard => "reinhard",
            Tonemap::Aces => "aces",
            Tonemap::Agx => "agx",
            Tonemap::PbrNeutral => "pbr-neutral",
        }
    }

    /// The transform of `name`.
    pub fn from_name(name: &str) -> Option<Tonemap> {
        Tonemap::ALL.into_iter().find(|t| t.name() == name)
    }

    /// The display-linear colour, each channel in [0, 1], of the scene-linear colour `c`
    /// (exposure applied; NaN shows as 0, and values beyond ±10¹⁸, where every curve has long
    /// reached white or black, as ±10¹⁸).
    pub fn apply(&self, c: [f64; 3]) -> [f64; 3] {
        let c = c.map(|v| if v.is_nan() { 0.0 } else { v.clamp(-1e18, 1e18) });
        let out = match self {
            Tonemap::Clamp => c,
            Tonemap::Reinhard => c.map(|v| v.max(0.0) / (1.0 + v.max(0.0))),
            Tonemap::Aces => mul(&ACES_OUTPUT, mul(&ACES_INPUT, c.map(|v| v / 0.6)).map(aces_fit)),
            Tonemap::Agx => {
                let (to_rec2020, outset) = agx_inverses();
                let v = mul(to_rec2020, c).map(|v| v.max(0.0));
                let v = mul(&AGX_INSET, v).map(|v| agx_contrast(agx_log(v)));
                let v = mul(outset, v).map(|v| v.max(0.0).powf(2.2));
                mul(&REC2020_TO_SRGB, v)
            }
            Tonemap::PbrNeutral => pbr_neutral(c.map(|v| v.max(0.0))),
        };
        out.map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) })
    }
}

/// The Khronos PBR Neutral tone mapper (its specification's equations) of a non-negative
/// linear Rec. 709 colour.
fn pbr_neutral(c: [f64; 3]) -> [f64; 3] {
    let x = c[0].min(c[1]).min(c[2]);
    let f = if x <= 2.0 * F90 { x - x * x / (4.0 * F90) } else { F90 };
    let p = (c[0] - f).max(c[1] - f).max(c[2] - f);
    if p <= KS {
        return c.map(|v| v - f);
    }
    let pn = 1.0 - (1.0 - KS) * (1.0 - KS) / (p + 1.0 - 2.0 * KS);
    let g = 1.0 / (KD * (p - pn) + 1.0);
    c.map(|v| (v - f) * pn / p * g + pn * (1.0 - g))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 20 greys from 10⁻³ to 10³, evenly spaced in log.
    fn greys() -> Vec<f64> {
        (0..20).map(|i| 10f64.powf(-3.0 + 6.0 * i as f64 / 19.0)).collect()
    }

    /// On greys each transform reduces to its published scalar curve: the ACES and AgX matrices
    /// keep grey grey (their rows sum to 1), so ACES is the fit at x/0.6 and AgX the sigmoid of
    /// the log encoding raised to 2.2. Each maps 0 to 0, rises monotonically, and stays in
    /// [0, 1].
    #[test]
    fn tone_curves_on_greys_are_the_published_formulas() {
        let curve = |t: Tonemap, x: f64| -> f64 {
            match t {
                Tonemap::Clamp => x.min(1.0),
                Tonemap::Reinhard => x / (1.0 + x),
                Tonemap::Aces => aces_fit(x / 0.6).clamp(0.0, 1.0),
                Tonemap::Agx => agx_contrast(agx_log(x)).max(0.0).powf(2.2).min(1.0),
                // Below K_s + F₉₀ a grey is shown less its offset; above, compressed to p_n.
                Tonemap::PbrNeutral => {
                    let f = if x <= 0.08 { x - x * x / 0.16 } else { 0.04 };
                    let p = x - f;
                    if p <= 0.76 { p } else { 1.0 - 0.24 * 0.24 / (p + 1.0 - 1.52) }
                }
            }
        };
        for t in Tonemap::ALL {
            assert_eq!(t.apply([0.0; 3]), [0.0; 3], "{t:?} maps 0 to 0");
            let mut last = 0.0;
            for x in greys() {
                let out = t.apply([x; 3]);
                let expected = curve(t, x);
                for c in out {
                    assert!((c - expected).abs() < 2e-4, "{t:?}({x}) = {out:?}, expected {expected}");
                    assert!((0.0..=1.0).contains(&c));
                }
                assert!(out[1] >= last, "{t:?} rises at {x}");
                last = out[1];
            }
        }
        // Points of the curves: Reinhard maps 1 to ½; three.js's ACES maps 1 to 0.7634 and
        // middle grey 0.18 to 0.2131; AgX's middle grey lands at 0.606 of its log range.
        assert!((Tonemap::Reinhard.apply([1.0; 3])[0] - 0.5).abs() < 1e-12);
        assert!((Tonemap::Aces.apply([1.0; 3])[0] - 0.76340).abs() < 1e-4 && (Tonemap::Aces.apply([0.18; 3])[1] - 0.21311).abs() < 1e-4);
        assert!((agx_log(0.18) - 10.0 / 16.499999).abs() < 1e-5);
    }

    /// The PBR Neutral specification's guarantees: colours with every channel in [0.08, 0.8]
    /// come out less F₉₀ = 0.04 exactly; no hue shift anywhere (the output minus its grey
    /// component is the input's, scaled); the output within [0, 1].
    #[test]
    fn pbr_neutral_keeps_its_specified_guarantees() {
        for c in [[0.08, 0.5, 0.8], [0.3, 0.3, 0.3], [0.75, 0.1, 0.42]] {
            let out = Tonemap::PbrNeutral.apply(c);
            for k in 0..3 {
                assert!((out[k] - (c[k] - 0.04)).abs() < 1e-12, "{c:?} → {out:?}");
            }
        }
        for c in [[2.0, 0.5, 0.1], [40.0, 30.0, 1.0], [0.9, 0.02, 0.02], [500.0, 1.0, 200.0]] {
            let out = Tonemap::PbrNeutral.apply(c);
            let chroma = |v: [f64; 3]| {
                let m = (v[0] + v[1] + v[2]) / 3.0;
                v.map(|x| x - m)
            };
            let (a, b) = (chroma(c), chroma(out));
            let s = b[0] / a[0];
            for k in 0..3 {
                assert!((b[k] - s * a[k]).abs() < 1e-9 * (1.0 + a[k].abs()), "{c:?} → {out:?}: a hue shift");
            }
            assert!(s > 0.0 && out.iter().all(|v| (0.0..=1.0).contains(v)), "{c:?} → {out:?}");
        }
    }

    #[test]
    fn names_round_trip_and_bad_values_show_as_black_or_white() {
        for t in Tonemap::ALL {
            assert_eq!(Tonemap::from_name(t.name()), Some(t));
            assert_eq!(t.apply([f64::NAN; 3]), [0.0; 3], "{t:?}");
            let white = t.apply([f64::INFINITY; 3]);
            assert!(white.iter().all(|v| (0.0..=1.0).contains(v)), "{t:?}: {white:?}");
        }
        assert_eq!(Tonemap::from_name("filmic"), None);
    }
}
