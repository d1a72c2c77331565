//! The README's Results tables, generated: every controller with its
//! shipped gains on the four cases, one table per plant, as Markdown.
//! `cargo run --release --example metrics_table -- --plant both --markdown`
//! prints them; `-- --update-readme` rewrites them in `README.md` between
//! their markers (`<!-- qtra:results-nominal -->` … `<!-- /qtra:results-nominal -->`);
//! `tests/readme_results.rs` fails when the committed text differs.

use qtra_core::prelude::*;
use qtra_core::runner::run_metrics;

/// One table row's figures (units as in the header).
struct Row {
    settling: [f64; 3],
    chattering_roll: f64,
    rms_deg: f64,
    iae_deg_s: f64,
    tracking_pct: f64,
}

fn metrics(kind: ControllerKind, plant: PlantKind, scenario: ScenarioKind) -> Result<[[f64; 3]; 5], Error> {
    let params = Params::default();
    let sc = Scenario::new(scenario);
    let controller = qtra_shipped::shipped_gains(kind).build(&params.inertia)?;
    let m = run_metrics(controller, AnyPlant::new(plant, &params, &sc)?, &sc, &params, SimConfig::default())?;
    let get = |name: &str| m.get(name).expect("a metric of docs/MODEL.md §7");
    Ok([get("settling_time"), get("chattering"), get("rms_error_after_1s"), get("iae"), get("max_tracking_error_pct")])
}

fn row(kind: ControllerKind, plant: PlantKind) -> Result<Row, Error> {
    let step = metrics(kind, plant, ScenarioKind::Step)?;
    let worst = |v: [f64; 3]| v.iter().copied().fold(0.0, f64::max);
    Ok(Row {
        settling: step[0],
        chattering_roll: step[1][0],
        rms_deg: worst(metrics(kind, plant, ScenarioKind::Noise)?[2]).to_degrees(),
        iae_deg_s: metrics(kind, plant, ScenarioKind::Disturbance)?[3].iter().sum::<f64>().to_degrees(),
        tracking_pct: worst(metrics(kind, plant, ScenarioKind::Tracking)?[4]),
    })
}

/// Three significant digits, never an exponent (`7430`, `86.1`, `0.0128`).
fn sig3(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let magnitude = v.abs().log10().floor() as i32;
    if magnitude >= 3 {
        let unit = 10f64.powi(magnitude - 2);
        return format!("{:.0}", (v / unit).round() * unit);
    }
    let decimals = (2 - magnitude) as usize;
    let rounded = format!("{v:.decimals$}");
    // Rounding up can add a digit (9.995 -> 10.00): redo with one decimal less.
    let digits = rounded.chars().filter(|c| c.is_ascii_digit()).skip_while(|c| *c == '0').count();
    if digits > 3 && decimals > 0 {
        format!("{v:.prec$}", prec = decimals - 1)
    } else {
        rounded
    }
}

fn settling(v: [f64; 3]) -> (String, f64) {
    let missing: Vec<&str> =
        ["roll", "pitch", "yaw"].iter().zip(v).filter(|(_, t)| t.is_nan()).map(|(a, _)| *a).collect();
    match missing.len() {
        0 => {
            let worst = v.iter().copied().fold(0.0, f64::max);
            (format!("{worst:.3}"), worst)
        }
        3 => ("not settled".into(), f64::INFINITY),
        _ => (format!("not settled ({})", missing.join(", ")), f64::INFINITY),
    }
}

/// The Markdown table of `plant` (header, separator, one row per
/// controller), each column's best value in bold.
pub fn readme_table(plant: PlantKind) -> Result<String, Error> {
    let rows: Vec<(ControllerKind, Row)> =
        ControllerKind::ALL.iter().map(|&k| row(k, plant).map(|r| (k, r))).collect::<Result<_, _>>()?;
    let cells: Vec<[(String, f64); 5]> = rows
        .iter()
        .map(|(_, r)| {
            [
                settling(r.settling),
                (sig3(r.chattering_roll), r.chattering_roll),
                (sig3(r.rms_deg), r.rms_deg),
                (format!("{:.3}", r.iae_deg_s), r.iae_deg_s),
                (sig3(r.tracking_pct), r.tracking_pct),
            ]
        })
        .collect();
    let mut out = String::from(
        "| controller | step: settling s (worst axis) | step: chattering (roll, N·m/s) | \
         noise: RMS error after 1 s, ° (worst axis) | disturbance: IAE, °·s (sum) | tracking: max error % (worst axis) |\n\
         |---|---|---|---|---|---|\n",
    );
    for (i, (kind, _)) in rows.iter().enumerate() {
        out.push_str(&format!("| {} |", kind.name()));
        for col in 0..5 {
            let best = cells.iter().map(|c| c[col].1).fold(f64::INFINITY, f64::min);
            let (text, v) = &cells[i][col];
            if *v == best {
                out.push_str(&format!(" **{text}** |"));
            } else {
                out.push_str(&format!(" {text} |"));
            }
        }
        out.push('\n');
    }
    Ok(out)
}

/// The marker pair around `plant`'s table in README.md.
pub fn markers(plant: PlantKind) -> (String, String) {
    (format!("<!-- qtra:results-{} -->", plant.name()), format!("<!-- /qtra:results-{} -->", plant.name()))
}

/// `readme` with the text between each plant's markers replaced by a fresh
/// [`readme_table`]; an error names a missing marker.
pub fn update_readme(readme: &str) -> Result<String, String> {
    let mut text = readme.to_string();
    for plant in PlantKind::ALL {
        let (open, close) = markers(plant);
        let start = text.find(&open).ok_or_else(|| format!("README has no {open}"))? + open.len();
        let end = text[start..].find(&close).ok_or_else(|| format!("README has no {close}"))? + start;
        let table = readme_table(plant).map_err(|e| e.to_string())?;
        text.replace_range(start..end, &format!("\n{table}"));
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::sig3;

    #[test]
    fn three_significant_digits_never_use_an_exponent() {
        let cases = [
            (7431.2, "7430"),
            (86.14, "86.1"),
            (0.01283, "0.0128"),
            (0.0098, "0.00980"),
            (9.996, "10.0"),
            (200.0, "200"),
        ];
        for (v, s) in cases {
            assert_eq!(sig3(v), s, "{v}");
        }
    }
}
