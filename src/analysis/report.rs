//! The converge report: one [`Row`] per render, [`Summary`] means over
//! repeats, power-law [`Fit`]s, and their CSV, JSON and text-table forms.
//!
//! The column meanings are documented in `docs/convergence.md`; the field
//! docs here give the units.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;

use super::converge::ConvergeReport;
use crate::stats::metrics::{PowerLawFit, efficiency, fit_power_law};

/// One render.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// The combination's label (`key=value …` or `base`).
    pub combination: String,
    /// The varied keys' values.
    pub values: BTreeMap<String, String>,
    /// The budget's label (`spp 16`, `time 2s`).
    pub budget: String,
    /// The spp budget, if the budget is spp.
    pub spp_budget: Option<u32>,
    /// The time limit in seconds, if the budget is a time.
    pub time_limit_s: Option<f64>,
    /// Repeat index.
    pub repeat: u32,
    /// The seed.
    pub seed: u64,
    /// Samples per pixel rendered.
    pub spp: u64,
    /// Passes rendered.
    pub passes: u32,
    /// Wall time of the render loop, seconds.
    pub wall_s: f64,
    /// Accelerator build time, seconds.
    pub build_s: f64,
    /// Camera samples.
    pub samples: u64,
    /// Rays of every kind.
    pub rays: u64,
    /// Camera rays.
    pub camera_rays: u64,
    /// Bounce rays.
    pub bounce_rays: u64,
    /// Shadow rays.
    pub shadow_rays: u64,
    /// Camera samples per second.
    pub samples_per_s: f64,
    /// Rays per second.
    pub rays_per_s: f64,
    /// Mean squared error against the reference.
    pub mse: f64,
    /// Root mean squared error.
    pub rmse: f64,
    /// Relative MSE.
    pub rel_mse: f64,
    /// Mean of the render's per-pixel variance estimate.
    pub mean_variance: Option<f64>,
    /// Mean of the reference's per-pixel variance.
    pub reference_variance: Option<f64>,
    /// Predicted MSE, `mean_variance + reference_variance`.
    pub predicted_mse: Option<f64>,
    /// `predicted_mse / mse`.
    pub predicted_over_measured: Option<f64>,
    /// `mse − predicted_mse` (squared bias estimate).
    pub excess_mse: Option<f64>,
    /// Largest |Z| over channels.
    pub z_max: Option<f64>,
    /// `1 / (mse · wall_s)`, 1/(unit² s).
    pub efficiency: Option<f64>,
    /// `wall_s / time_limit_s − 1`.
    pub time_limit_deviation: Option<f64>,
    /// Why the render stopped.
    pub stop: String,
    /// Rejected samples.
    pub rejected: u64,
}

/// Means over the repeats of one (combination, budget).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// The combination's label.
    pub combination: String,
    /// The budget's label.
    pub budget: String,
    /// Renders averaged.
    pub repeats: usize,
    /// Mean spp.
    pub spp: f64,
    /// Mean wall time, seconds.
    pub wall_s: f64,
    /// Mean MSE.
    pub mse: f64,
    /// `√(mean MSE)`.
    pub rmse: f64,
    /// Mean relative MSE.
    pub rel_mse: f64,
    /// Mean predicted MSE over mean MSE.
    pub predicted_over_measured: Option<f64>,
    /// Mean excess MSE.
    pub excess_mse: Option<f64>,
    /// `1 / (mean MSE · mean wall)`.
    pub efficiency: Option<f64>,
    /// Mean rays per second.
    pub rays_per_s: f64,
    /// Mean of `wall / time_limit − 1`.
    pub time_limit_deviation: Option<f64>,
    /// Largest |`wall / time_limit − 1`|.
    pub time_limit_worst: Option<f64>,
}

/// `RMSE ≈ C · xˢˡᵒᵖᵉ` of one combination, x = spp or seconds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fit {
    /// The combination's label.
    pub combination: String,
    /// `spp` or `seconds`.
    pub against: String,
    /// Points fitted.
    pub points: usize,
    /// The exponent.
    pub slope: f64,
    /// The constant (RMSE at x = 1).
    pub constant: f64,
    /// R² of the log–log fit.
    pub r_squared: f64,
}

fn mean(xs: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

fn mean_opt(xs: &[Option<f64>]) -> Option<f64> {
    let v: Vec<f64> = xs.iter().copied().collect::<Option<Vec<f64>>>()?;
    (!v.is_empty()).then(|| mean(v.into_iter()))
}

/// Groups `rows` by (combination, budget) in first-seen order.
pub fn summarize(rows: &[Row]) -> Vec<Summary> {
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in rows {
        let key = (r.combination.clone(), r.budget.clone());
        if !keys.contains(&key) {
            keys.push(key);
        }
    }
    keys.into_iter()
        .map(|(combination, budget)| {
            let group: Vec<&Row> = rows
                .iter()
                .filter(|r| r.combination == combination && r.budget == budget)
                .collect();
            let mse = mean(group.iter().map(|r| r.mse));
            let wall = mean(group.iter().map(|r| r.wall_s));
            let predicted: Vec<Option<f64>> = group.iter().map(|r| r.predicted_mse).collect();
            let excess: Vec<Option<f64>> = group.iter().map(|r| r.excess_mse).collect();
            let deviation: Vec<Option<f64>> =
                group.iter().map(|r| r.time_limit_deviation).collect();
            Summary {
                repeats: group.len(),
                spp: mean(group.iter().map(|r| r.spp as f64)),
                wall_s: wall,
                mse,
                rmse: mse.sqrt(),
                rel_mse: mean(group.iter().map(|r| r.rel_mse)),
                predicted_over_measured: mean_opt(&predicted).map(|p| p / mse),
                excess_mse: mean_opt(&excess),
                efficiency: efficiency(mse, wall),
                rays_per_s: mean(group.iter().map(|r| r.rays_per_s)),
                time_limit_deviation: mean_opt(&deviation),
                time_limit_worst: deviation
                    .iter()
                    .copied()
                    .collect::<Option<Vec<f64>>>()
                    .map(|d| d.iter().fold(0.0f64, |a, &b| a.max(b.abs()))),
                combination,
                budget,
            }
        })
        .collect()
}

fn fit_of(combination: &str, against: &str, points: &[(f64, f64)]) -> Option<Fit> {
    let x: Vec<f64> = points.iter().map(|p| p.0).collect();
    let y: Vec<f64> = points.iter().map(|p| p.1).collect();
    let PowerLawFit {
        slope,
        constant,
        r_squared,
    } = fit_power_law(&x, &y)?;
    Some(Fit {
        combination: combination.to_string(),
        against: against.to_string(),
        points: points.len(),
        slope,
        constant,
        r_squared,
    })
}

/// Per combination: RMSE against spp (spp budgets) and against seconds
/// (every budget), when at least two points exist.
pub fn fits(summary: &[Summary]) -> Vec<Fit> {
    let mut names: Vec<&str> = Vec::new();
    for s in summary {
        if !names.contains(&s.combination.as_str()) {
            names.push(&s.combination);
        }
    }
    let mut out = Vec::new();
    for name in names {
        let group: Vec<&Summary> = summary.iter().filter(|s| s.combination == name).collect();
        let by_spp: Vec<(f64, f64)> = group
            .iter()
            .filter(|s| s.budget.starts_with("spp"))
            .map(|s| (s.spp, s.rmse))
            .collect();
        let by_time: Vec<(f64, f64)> = group.iter().map(|s| (s.wall_s, s.rmse)).collect();
        out.extend(fit_of(name, "spp", &by_spp));
        out.extend(fit_of(name, "seconds", &by_time));
    }
    out
}

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v:e}"))
}

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// The rows as CSV: a header, then one line per render; the varied keys
/// get a column each after `combination`.
pub fn to_csv(report: &ConvergeReport) -> String {
    let mut header = vec!["combination".to_string()];
    header.extend(report.varied.iter().cloned());
    header.extend(
        [
            "budget",
            "spp_budget",
            "time_limit_s",
            "repeat",
            "seed",
            "spp",
            "passes",
            "wall_s",
            "build_s",
            "samples",
            "rays",
            "camera_rays",
            "bounce_rays",
            "shadow_rays",
            "samples_per_s",
            "rays_per_s",
            "mse",
            "rmse",
            "rel_mse",
            "mean_variance",
            "reference_variance",
            "predicted_mse",
            "predicted_over_measured",
            "excess_mse",
            "z_max",
            "efficiency",
            "time_limit_deviation",
            "stop",
            "rejected",
        ]
        .map(String::from),
    );
    let mut out = header.join(",") + "\n";
    for r in &report.rows {
        let mut fields = vec![csv_field(&r.combination)];
        for k in &report.varied {
            fields.push(csv_field(r.values.get(k).map_or("", String::as_str)));
        }
        fields.extend([
            csv_field(&r.budget),
            r.spp_budget.map_or(String::new(), |n| n.to_string()),
            r.time_limit_s.map_or(String::new(), |t| t.to_string()),
            r.repeat.to_string(),
            r.seed.to_string(),
            r.spp.to_string(),
            r.passes.to_string(),
            format!("{:.6}", r.wall_s),
            format!("{:.6}", r.build_s),
            r.samples.to_string(),
            r.rays.to_string(),
            r.camera_rays.to_string(),
            r.bounce_rays.to_string(),
            r.shadow_rays.to_string(),
            format!("{:.1}", r.samples_per_s),
            format!("{:.1}", r.rays_per_s),
            format!("{:e}", r.mse),
            format!("{:e}", r.rmse),
            format!("{:e}", r.rel_mse),
            opt(r.mean_variance),
            opt(r.reference_variance),
            opt(r.predicted_mse),
            opt(r.predicted_over_measured),
            opt(r.excess_mse),
            opt(r.z_max),
            opt(r.efficiency),
            opt(r.time_limit_deviation),
            r.stop.clone(),
            r.rejected.to_string(),
        ]);
        out += &fields.join(",");
        out.push('\n');
    }
    out
}

/// The report as pretty JSON.
pub fn to_json(report: &ConvergeReport) -> String {
    serde_json::to_string_pretty(report).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

fn cell(x: Option<f64>, precision: usize) -> String {
    x.map_or("-".into(), |v| format!("{v:.precision$e}"))
}

/// The summary as a text table (stdout), then the fits.
pub fn to_table(report: &ConvergeReport) -> String {
    let width = report
        .summary
        .iter()
        .map(|s| s.combination.len())
        .max()
        .unwrap_or(4)
        .max(11);
    let mut out = format!(
        "{:<width$}  {:<11} {:>8} {:>9} {:>10} {:>10} {:>9} {:>10} {:>8} {:>8}\n",
        "combination",
        "budget",
        "spp",
        "time [s]",
        "RMSE",
        "relMSE",
        "pred/meas",
        "1/(MSE·T)",
        "Mrays/s",
        "T dev"
    );
    for s in &report.summary {
        let _ = writeln!(
            out,
            "{:<width$}  {:<11} {:>8.0} {:>9.3} {:>10} {:>10} {:>9} {:>10} {:>8.2} {:>8}",
            s.combination,
            s.budget,
            s.spp,
            s.wall_s,
            cell(Some(s.rmse), 3),
            cell(Some(s.rel_mse), 3),
            s.predicted_over_measured
                .map_or("-".into(), |p| format!("{p:.3}")),
            cell(s.efficiency, 3),
            s.rays_per_s / 1e6,
            s.time_limit_deviation
                .map_or("-".into(), |d| format!("{:+.2}%", 100.0 * d)),
        );
    }
    for f in &report.fits {
        let _ = writeln!(
            out,
            "fit {}: RMSE ≈ {:.3e} · {}^{:.3} (R² {:.3}, {} points)",
            f.combination, f.constant, f.against, f.slope, f.r_squared, f.points
        );
    }
    out
}
