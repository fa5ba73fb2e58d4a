//! Render settings: one struct, one `set(key, value)` for every source.
//!
//! The `[render]` table of a scene file, the `ember render` flags and (in
//! `ember converge`/`compare`) each `--vary key=value` all go through
//! [`Settings::set`], so a setting has one name, one parser and one error
//! message everywhere. [`SETTING_KEYS`] lists them with their meaning.

use std::fmt;
use std::str::FromStr;

use crate::accel::BackendChoice;
use crate::film::{Estimator, FilterKind};
use crate::light::LightSelection;
use crate::sampler::SamplerKind;

/// Every key [`Settings::set`] accepts, with what it means.
pub const SETTING_KEYS: &[(&str, &str)] = &[
    (
        "spp",
        "samples per pixel in total (default 64 unless time_limit or target_error is set)",
    ),
    (
        "pass_spp",
        "samples per pixel per pass (default: the largest power of 4 ≤ spp/8, at least 1)",
    ),
    (
        "max_depth",
        "maximum path segments, as Mitsuba counts them: 1 = emitters seen directly, 2 = direct light; \"inf\" = no limit (default 8)",
    ),
    (
        "rr_depth",
        "path vertices before Russian roulette starts (default 5)",
    ),
    ("rr", "Russian roulette on or off (default on)"),
    ("seed", "random seed (default 0)"),
    (
        "sampler",
        "independent, stratified, lhs, qmc, halton or qmc-passes (default qmc)",
    ),
    (
        "integrator",
        "which integrator renders the image: path, direct, simple, albedo, normal, depth or ao (default path)",
    ),
    (
        "strategy",
        "direct-lighting strategy of direct and path: light, bsdf, balance or power (default power)",
    ),
    (
        "light_samples",
        "light samples per shading point (default 1)",
    ),
    ("bsdf_samples", "BSDF samples per shading point (default 1)"),
    (
        "light_selection",
        "how one light is chosen per sample: power (∝ emitted power, default) or uniform",
    ),
    ("accel", "ray traversal: auto, embree or bvh (default auto)"),
    ("threads", "worker threads; 0 = one per core (default 0)"),
    (
        "time_limit",
        "seconds of rendering; passes shrink near the end so the render ends within about one 1-spp pass of it",
    ),
    ("resolution", "image size as WxH or W,H (default 640x480)"),
    (
        "crop",
        "render only pixels x0,y0 to x1,y1 (exclusive), image coordinates",
    ),
    (
        "filter",
        "pixel filter: box, tent, gaussian or mitchell (default box)",
    ),
    (
        "filter_radius",
        "filter radius in pixels (defaults: box 0.5, tent 1, gaussian 1.5, mitchell 2)",
    ),
    (
        "estimator",
        "weighted (Σ f·L / Σ f) or unbiased (Σ f·L / (N·p)) pixel estimator (default weighted)",
    ),
    (
        "aovs",
        "extra EXR layers: any of albedo, normal, depth, comma-separated",
    ),
    (
        "clamp",
        "clamp each sample's largest channel to this value (biased); 0 = off (default 0)",
    ),
    ("exposure", "PNG preview exposure in stops (default 0)"),
    (
        "light_scale",
        "multiply the emission of every light by this factor (default 1)",
    ),
    (
        "target_error",
        "stop once the estimated relative standard error is below this (see target_percentile)",
    ),
    (
        "target_percentile",
        "judge target_error by this percentile (0–100) of per-pixel relative errors instead of the image mean",
    ),
    (
        "adaptive",
        "adaptive sampling on or off: a pilot of uniform passes, then the rest of the spp (or of the time) spread over pixels in proportion to their neighbours' noise; unbiased (needs the box filter and the independent or qmc sampler; default off)",
    ),
    (
        "adaptive_pilot",
        "fraction of the spp (or of the time_limit) the adaptive pilot takes, in (0, 1) (default 0.25; at least two passes; two passes with only target_error)",
    ),
];

/// What went wrong setting a key.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("setting \"{key}\" = \"{value}\": {message}")]
pub struct SettingError {
    /// The key.
    pub key: String,
    /// The value text.
    pub value: String,
    /// Why it was refused.
    pub message: String,
}

/// Direct-lighting strategy of the `direct` and `path` integrators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Strategy {
    /// Light sampling only.
    Light,
    /// BSDF sampling only.
    Bsdf,
    /// MIS, balance heuristic.
    Balance,
    /// MIS, power heuristic (β = 2).
    Power,
}

impl Strategy {
    /// The setting name.
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Light => "light",
            Strategy::Bsdf => "bsdf",
            Strategy::Balance => "balance",
            Strategy::Power => "power",
        }
    }
}

/// Extra image layers besides RGB and variance.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct AovSelection {
    /// First-hit diffuse albedo.
    pub albedo: bool,
    /// First-hit shading normal (world space).
    pub normal: bool,
    /// First-hit distance along the camera ray.
    pub depth: bool,
    /// Accepted camera samples per pixel.
    pub samples: bool,
}

impl AovSelection {
    /// Whether any AOV is requested.
    pub fn any(&self) -> bool {
        self.albedo || self.normal || self.depth
    }
}

/// Every render setting, with defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Total samples per pixel; `None` = until `time_limit` (or Ctrl-C).
    pub spp: Option<u32>,
    /// Samples per pixel per pass; `None` = automatic ([`Settings::pass_spp`]).
    pub pass_spp: Option<u32>,
    /// Maximum path segments (Mitsuba's count); `u32::MAX` = no limit.
    pub max_depth: u32,
    /// Path vertices before Russian roulette.
    pub rr_depth: u32,
    /// Russian roulette enabled.
    pub rr: bool,
    /// Random seed.
    pub seed: u64,
    /// Sampler.
    pub sampler: SamplerKind,
    /// Integrator name (see [`crate::integrator::NAMES`]).
    pub integrator: String,
    /// Direct-lighting strategy.
    pub strategy: Strategy,
    /// Light samples per shading point.
    pub light_samples: u32,
    /// BSDF samples per shading point.
    pub bsdf_samples: u32,
    /// How integrators choose one light per sample.
    pub light_selection: LightSelection,
    /// Accelerator.
    pub accel: BackendChoice,
    /// Worker threads (0 = all cores).
    pub threads: usize,
    /// Time budget in seconds, counted from the start of rendering.
    pub time_limit: Option<f64>,
    /// Image width and height in pixels.
    pub resolution: (u32, u32),
    /// Crop window `[x0, y0, x1, y1)` in pixels.
    pub crop: Option<[u32; 4]>,
    /// Pixel filter.
    pub filter: FilterKind,
    /// Filter radius in pixels (`None` = the filter's default).
    pub filter_radius: Option<f32>,
    /// Pixel estimator.
    pub estimator: Estimator,
    /// Extra EXR layers.
    pub aovs: AovSelection,
    /// Per-sample clamp of the largest channel (0 = off).
    pub clamp: f32,
    /// PNG exposure in stops.
    pub exposure: f32,
    /// Factor on the emission of every light (1 = as the scene says). The
    /// image is linear in emission, so the render loop applies it to each
    /// sample's radiance and to splats, before `clamp`.
    pub light_scale: f32,
    /// Stop once the estimated relative standard error falls below this
    /// (see [`crate::render::estimated_error`]); `None` = no such stop.
    pub target_error: Option<f64>,
    /// Judge `target_error` by this percentile (in (0, 100]) of the
    /// per-pixel relative errors; `None` = by the image mean.
    pub target_percentile: Option<f64>,
    /// Adaptive sampling ([`crate::render::adaptive`]).
    pub adaptive: bool,
    /// Fraction of the spp the adaptive pilot takes.
    pub adaptive_pilot: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            spp: None,
            pass_spp: None,
            max_depth: 8,
            rr_depth: 5,
            rr: true,
            seed: 0,
            sampler: SamplerKind::Qmc,
            integrator: crate::integrator::DEFAULT.to_string(),
            strategy: Strategy::Power,
            light_samples: 1,
            bsdf_samples: 1,
            light_selection: LightSelection::Power,
            accel: BackendChoice::Auto,
            threads: 0,
            time_limit: None,
            resolution: (640, 480),
            crop: None,
            filter: FilterKind::Box,
            filter_radius: None,
            estimator: Estimator::Weighted,
            aovs: AovSelection::default(),
            clamp: 0.0,
            exposure: 0.0,
            light_scale: 1.0,
            target_error: None,
            target_percentile: None,
            adaptive: false,
            adaptive_pilot: crate::render::adaptive::DEFAULT_PILOT,
        }
    }
}

/// Default total spp when neither `spp` nor `time_limit` is given.
pub const DEFAULT_SPP: u32 = 64;

fn parse<T: FromStr>(value: &str, what: &str) -> Result<T, String> {
    value.trim().parse().map_err(|_| format!("expected {what}"))
}

fn positive_u32(value: &str) -> Result<u32, String> {
    let n: u32 = parse(value, "a positive integer")?;
    if n == 0 {
        return Err("must be at least 1".into());
    }
    Ok(n)
}

fn finite_f32(value: &str, min: f32) -> Result<f32, String> {
    let x: f32 = parse(value, "a number")?;
    if !x.is_finite() || x < min {
        return Err(format!("expected a finite number ≥ {min}"));
    }
    Ok(x)
}

fn on_off(value: &str) -> Result<bool, String> {
    match value.trim() {
        "on" | "true" | "1" | "yes" => Ok(true),
        "off" | "false" | "0" | "no" => Ok(false),
        _ => Err("expected on or off".into()),
    }
}

fn parse_resolution(value: &str) -> Result<(u32, u32), String> {
    let parts: Vec<&str> = value.split(['x', 'X', ',']).map(str::trim).collect();
    let [w, h] = parts[..] else {
        return Err("expected WxH, e.g. 640x480".into());
    };
    let w: u32 = parse(w, "an integer width")?;
    let h: u32 = parse(h, "an integer height")?;
    if w == 0 || h == 0 {
        return Err("width and height must be at least 1".into());
    }
    if u64::from(w) * u64::from(h) > 1 << 28 {
        return Err("more than 2^28 pixels".into());
    }
    Ok((w, h))
}

fn parse_crop(value: &str) -> Result<[u32; 4], String> {
    let parts = value
        .split(',')
        .map(|p| parse::<u32>(p, "four integers x0,y0,x1,y1"))
        .collect::<Result<Vec<_>, _>>()?;
    let [x0, y0, x1, y1] = parts[..] else {
        return Err("expected four integers x0,y0,x1,y1".into());
    };
    if x1 <= x0 || y1 <= y0 {
        return Err("the window is empty (need x0 < x1 and y0 < y1)".into());
    }
    Ok([x0, y0, x1, y1])
}

fn parse_aovs(value: &str) -> Result<AovSelection, String> {
    let mut aovs = AovSelection::default();
    for name in value.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        match name {
            "albedo" => aovs.albedo = true,
            "normal" => aovs.normal = true,
            "depth" => aovs.depth = true,
            "samples" => aovs.samples = true,
            "none" => {}
            _ => {
                return Err(format!(
                    "unknown AOV \"{name}\" (expected albedo, normal, depth)"
                ));
            }
        }
    }
    Ok(aovs)
}

impl Settings {
    /// Sets `key` from its text form; the error names the key, the value
    /// and what would be accepted. Used by the scene file's `[render]`
    /// table, the command-line flags and `--vary`.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), SettingError> {
        self.set_inner(key, value).map_err(|message| SettingError {
            key: key.to_string(),
            value: value.to_string(),
            message,
        })
    }

    fn set_inner(&mut self, key: &str, value: &str) -> Result<(), String> {
        let v = value.trim();
        match key {
            "spp" => self.spp = Some(positive_u32(v)?),
            "pass_spp" => self.pass_spp = Some(positive_u32(v)?),
            "max_depth" => {
                self.max_depth = match v {
                    "inf" | "infinite" | "unlimited" => u32::MAX,
                    _ => positive_u32(v)?,
                }
            }
            "rr_depth" => self.rr_depth = parse(v, "a non-negative integer")?,
            "rr" => self.rr = on_off(v)?,
            "seed" => self.seed = parse(v, "a non-negative integer")?,
            "sampler" => self.sampler = v.parse().map_err(|e: crate::Error| e.to_string())?,
            "integrator" => {
                if !crate::integrator::NAMES.contains(&v) {
                    return Err(format!(
                        "unknown integrator (expected one of: {})",
                        crate::integrator::NAMES.join(", ")
                    ));
                }
                self.integrator = v.to_string();
            }
            "strategy" => {
                self.strategy = match v {
                    "light" => Strategy::Light,
                    "bsdf" => Strategy::Bsdf,
                    "balance" => Strategy::Balance,
                    "power" => Strategy::Power,
                    _ => return Err("expected light, bsdf, balance or power".into()),
                }
            }
            "light_samples" => self.light_samples = parse(v, "a non-negative integer")?,
            "bsdf_samples" => self.bsdf_samples = parse(v, "a non-negative integer")?,
            "light_selection" => {
                self.light_selection = match v {
                    "power" => LightSelection::Power,
                    "uniform" => LightSelection::Uniform,
                    _ => return Err("expected power or uniform".into()),
                }
            }
            "accel" => self.accel = v.parse()?,
            "threads" => self.threads = parse(v, "a non-negative integer")?,
            "time_limit" => {
                let t: f64 = parse(v, "a number of seconds")?;
                if !(t.is_finite() && t > 0.0) {
                    return Err("expected a positive number of seconds".into());
                }
                self.time_limit = Some(t);
            }
            "resolution" => self.resolution = parse_resolution(v)?,
            "crop" => self.crop = Some(parse_crop(v)?),
            "filter" => self.filter = v.parse()?,
            "filter_radius" => {
                let r = finite_f32(v, 0.0)?;
                if r <= 0.0 {
                    return Err("the radius must be positive".into());
                }
                self.filter_radius = Some(r);
            }
            "estimator" => self.estimator = v.parse()?,
            "aovs" => self.aovs = parse_aovs(v)?,
            "clamp" => self.clamp = finite_f32(v, 0.0)?,
            "exposure" => {
                let x: f32 = parse(v, "a number of stops")?;
                if !x.is_finite() {
                    return Err("expected a finite number of stops".into());
                }
                self.exposure = x;
            }
            "light_scale" => self.light_scale = finite_f32(v, 0.0)?,
            "target_error" => {
                let e: f64 = parse(v, "a relative error, e.g. 0.01")?;
                if !(e.is_finite() && e > 0.0) {
                    return Err("expected a positive relative error".into());
                }
                self.target_error = Some(e);
            }
            "target_percentile" => {
                let q: f64 = parse(v, "a percentile in (0, 100]")?;
                if !(q > 0.0 && q <= 100.0) {
                    return Err("expected a percentile in (0, 100]".into());
                }
                self.target_percentile = Some(q);
            }
            "adaptive" => self.adaptive = on_off(v)?,
            "adaptive_pilot" => {
                let f: f64 = parse(v, "a fraction in (0, 1)")?;
                if !(f > 0.0 && f < 1.0) {
                    return Err("expected a fraction in (0, 1)".into());
                }
                self.adaptive_pilot = f;
            }
            _ => {
                let keys: Vec<&str> = SETTING_KEYS.iter().map(|(k, _)| *k).collect();
                return Err(format!(
                    "unknown setting (expected one of: {})",
                    keys.join(", ")
                ));
            }
        }
        Ok(())
    }

    /// Parses `key=value` and sets it (the `--set` and `--vary` form).
    pub fn set_pair(&mut self, pair: &str) -> Result<(), SettingError> {
        match pair.split_once('=') {
            Some((k, v)) => self.set(k.trim(), v),
            None => Err(SettingError {
                key: pair.to_string(),
                value: String::new(),
                message: "expected key=value".into(),
            }),
        }
    }

    /// Total spp to render: `spp`, or unlimited with a time limit or a
    /// target error, or [`DEFAULT_SPP`].
    pub fn target_spp(&self) -> Option<u32> {
        match (self.spp, self.time_limit, self.target_error) {
            (Some(n), _, _) => Some(n),
            (None, None, None) => Some(DEFAULT_SPP),
            (None, _, _) => None,
        }
    }

    /// Samples per pixel per pass: `pass_spp` if set (capped at the total),
    /// otherwise the largest power of 4 (a perfect square and a power of
    /// two, so stratified and QMC samplers both get a good N) not above
    /// spp/8, so that at least 8 passes estimate the variance; 16 when the
    /// total is open-ended.
    pub fn pass_spp(&self) -> u32 {
        let total = self.target_spp();
        if let Some(n) = self.pass_spp {
            return total.map_or(n, |t| n.min(t));
        }
        let Some(total) = total else { return 16 };
        let mut n = 1u32;
        while n * 4 <= total / 8 {
            n *= 4;
        }
        n
    }

    /// The value of `key` as text (for reports and EXR headers).
    pub fn value_text(&self, key: &str) -> Option<String> {
        Some(match key {
            "spp" => self
                .target_spp()
                .map_or("unlimited".into(), |n| n.to_string()),
            "pass_spp" => self.pass_spp().to_string(),
            "max_depth" if self.max_depth == u32::MAX => "inf".into(),
            "max_depth" => self.max_depth.to_string(),
            "rr_depth" => self.rr_depth.to_string(),
            "rr" => if self.rr { "on" } else { "off" }.into(),
            "seed" => self.seed.to_string(),
            "sampler" => self.sampler.to_string(),
            "integrator" => self.integrator.clone(),
            "strategy" => self.strategy.name().into(),
            "light_selection" => match self.light_selection {
                LightSelection::Power => "power",
                LightSelection::Uniform => "uniform",
            }
            .into(),
            "accel" => format!("{:?}", self.accel).to_lowercase(),
            "filter" => self.filter.to_string(),
            "estimator" => self.estimator.to_string(),
            "resolution" => format!("{}x{}", self.resolution.0, self.resolution.1),
            "threads" => self.threads.to_string(),
            "clamp" => self.clamp.to_string(),
            "light_scale" => self.light_scale.to_string(),
            "time_limit" => self.time_limit.map_or("none".into(), |t| t.to_string()),
            "target_error" => self.target_error.map_or("none".into(), |e| e.to_string()),
            "adaptive" => if self.adaptive { "on" } else { "off" }.into(),
            "adaptive_pilot" => self.adaptive_pilot.to_string(),
            _ => return None,
        })
    }
}

impl fmt::Display for Settings {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let keys = [
            "resolution",
            "spp",
            "pass_spp",
            "sampler",
            "integrator",
            "max_depth",
        ];
        let parts: Vec<String> = keys
            .iter()
            .filter_map(|k| self.value_text(k).map(|v| format!("{k}={v}")))
            .collect();
        f.write_str(&parts.join(" "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_documented_key_is_settable() {
        let examples = [
            ("spp", "16"),
            ("pass_spp", "4"),
            ("max_depth", "inf"),
            ("rr_depth", "3"),
            ("rr", "off"),
            ("seed", "7"),
            ("sampler", "lhs"),
            ("integrator", "ao"),
            ("strategy", "balance"),
            ("light_samples", "2"),
            ("bsdf_samples", "0"),
            ("light_selection", "uniform"),
            ("accel", "bvh"),
            ("threads", "2"),
            ("time_limit", "1.5"),
            ("resolution", "32x16"),
            ("crop", "0,0,8,8"),
            ("filter", "mitchell"),
            ("filter_radius", "1.5"),
            ("estimator", "unbiased"),
            ("aovs", "albedo,depth"),
            ("clamp", "10"),
            ("exposure", "-1"),
            ("light_scale", "1.05"),
            ("target_error", "0.01"),
            ("target_percentile", "90"),
            ("adaptive", "on"),
            ("adaptive_pilot", "0.5"),
        ];
        assert_eq!(examples.len(), SETTING_KEYS.len());
        let mut s = Settings::default();
        for (k, v) in examples {
            s.set(k, v).unwrap_or_else(|e| panic!("{e}"));
        }
        assert_eq!(s.resolution, (32, 16));
        assert_eq!(s.max_depth, u32::MAX);
        assert!(s.aovs.albedo && s.aovs.depth && !s.aovs.normal);
    }

    #[test]
    fn errors_name_the_key_and_value() {
        let mut s = Settings::default();
        for (k, v) in [
            ("spp", "0"),
            ("resolution", "0x10"),
            ("sampler", "sobol9"),
            ("colour", "red"),
            ("crop", "4,4,2,8"),
            ("time_limit", "nan"),
            ("light_scale", "-1"),
            ("target_error", "0"),
            ("target_percentile", "101"),
            ("adaptive", "maybe"),
            ("adaptive_pilot", "1"),
        ] {
            let e = s.set(k, v).unwrap_err().to_string();
            assert!(e.contains(k) && e.contains(v), "{e}");
        }
    }

    #[test]
    fn automatic_pass_size_gives_at_least_eight_passes() {
        let mut s = Settings::default();
        for (spp, pass) in [(1, 1), (16, 1), (32, 4), (64, 4), (1024, 64), (12288, 1024)] {
            s.set("spp", &spp.to_string()).unwrap();
            assert_eq!(s.pass_spp(), pass, "spp {spp}");
        }
    }
}
