//! The README's generated figures: the Results tables (every controller with
//! its shipped gains on the four cases, one table per plant, as Markdown) and
//! the figures of "What this says about the paper's claims", each block
//! between its markers (`<!-- qtra:results-nominal -->` …
//! `<!-- /qtra:results-nominal -->`, `<!-- qtra:claims -->` …).
//! `cargo run --release --example metrics_table -- --plant both --markdown`
//! prints the tables; `-- --update-readme` rewrites every block in
//! `README.md`; `tests/readme_results.rs` fails when the committed text differs.

use qtra_alloc::AllocatorKind;
use qtra_core::allocation::AllocStatus;
use qtra_core::closed_loop::Sink;
use qtra_core::prelude::*;
use qtra_core::runner::run_metrics;

/// One table row's figures (units as in the header).
struct Row {
    settling: [f64; 3],
    chattering_roll: f64,
    rms_deg: f64,
    iae_deg_s: f64,
    tracking_pct: f64,
    growth: f64,
}

/// The size of the initial-state perturbation [`rounding_growth`] follows, rad.
pub const PERTURBATION: f64 = 1e-12;

/// A closed loop amplifies rounding "beyond 1e-6 over 10 s" (issue 22) when a
/// [`PERTURBATION`] of x_0 grows past this factor.
pub const GROWTH_FLAG: f64 = 1e6;

/// How much a closed loop amplifies a tiny difference: the largest
/// max_t ‖x(t) − x'(t)‖∞ / 1e-12 over the four cases, where x' starts with
/// φ_0 = 1e-12 rad instead of 0 (the same noise, gains and everything else).
pub fn rounding_growth(gains: AnyGains, plant: PlantKind) -> Result<f64, Error> {
    let params = Params::default();
    let config = SimConfig::default();
    let mut worst = 0.0_f64;
    for case in ScenarioKind::ALL {
        let mut trajectories = [Vec::new(), Vec::new()];
        for (i, x) in trajectories.iter_mut().enumerate() {
            let mut sc = Scenario::new(case);
            sc.x0[0] = i as f64 * PERTURBATION;
            let controller = gains.build(&params.inertia)?;
            let mut sim = Simulation::new(controller, AnyPlant::new(plant, &params, &sc)?, sc, &params, config)?;
            x.reserve(sim.steps());
            sim.run(&mut |s: &Sample| x.push(s.x));
        }
        let [a, b] = &trajectories;
        let gap = a.iter().zip(b).map(|(a, b)| (a - b).amax()).fold(0.0, f64::max);
        worst = worst.max(gap / PERTURBATION);
    }
    Ok(worst)
}

/// The `docs/MODEL.md` §7 metrics of one 10 s run at 1 kHz.
fn run(gains: AnyGains, plant: PlantKind, scenario: ScenarioKind, params: &Params) -> Result<Metrics, Error> {
    let sc = Scenario::new(scenario);
    let controller = gains.build(&params.inertia)?;
    run_metrics(controller, AnyPlant::new(plant, params, &sc)?, &sc, params, SimConfig::default())
}

/// A metric of `docs/MODEL.md` §7 by name, per channel.
fn metric(m: &Metrics, name: &str) -> [f64; 3] {
    m.get(name).expect("a metric of docs/MODEL.md §7")
}

fn metrics(kind: ControllerKind, plant: PlantKind, scenario: ScenarioKind) -> Result<[[f64; 3]; 5], Error> {
    let m = run(qtra_shipped::shipped_gains(kind), plant, scenario, &Params::default())?;
    let get = |name: &str| metric(&m, name);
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
        growth: rounding_growth(qtra_shipped::shipped_gains(kind), plant)?,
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
    Ok(table_of(&rows(plant)?))
}

/// Every controller's row on `plant`.
fn rows(plant: PlantKind) -> Result<Vec<(ControllerKind, Row)>, Error> {
    ControllerKind::ALL.iter().map(|&k| row(k, plant).map(|r| (k, r))).collect()
}

fn table_of(rows: &[(ControllerKind, Row)]) -> String {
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
         noise: RMS error after 1 s, ° (worst axis) | disturbance: IAE, °·s (sum) | tracking: max error % (worst axis) | \
         rounding growth (worst case) |\n\
         |---|---|---|---|---|---|---|\n",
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
        let g = rows[i].1.growth;
        let flag = if g > GROWTH_FLAG { " ⚠" } else { "" };
        out.push_str(&format!(" {g:.1e}{flag} |\n"));
    }
    out
}

/// The marker pair around `plant`'s table in README.md.
pub fn markers(plant: PlantKind) -> (String, String) {
    block_markers(&format!("results-{}", plant.name()))
}

fn block_markers(name: &str) -> (String, String) {
    (format!("<!-- qtra:{name} -->"), format!("<!-- /qtra:{name} -->"))
}

/// ANNSMC's chattering over plain SMC's at equal c and η, every channel of
/// `step` (`docs/MODEL.md` §7), for the five settings
/// `crates/qtra-core/tests/nn_annsmc.rs` checks: (c, η, λ, ρ) = the defaults,
/// the spec's λ = 0 reading, two other surfaces and gains, and ρ = 1.
pub fn equal_c_eta_chattering_ratios() -> Result<Vec<f64>, Error> {
    let mut ratios = Vec::new();
    for (c, eta, lambda, rho) in [
        (5.0, 2.0, 20.0, 0.0),
        (5.0, 2.0, 0.0, 0.0),
        (3.0, 1.0, 20.0, 0.0),
        (8.0, 3.0, 20.0, 0.0),
        (5.0, 2.0, 20.0, 1.0),
    ] {
        let g = AnnsmcGains {
            c: Vec3::repeat(c),
            eta: Vec3::repeat(eta),
            lambda: Vec3::repeat(lambda),
            rho: Vec3::repeat(rho),
            ..Default::default()
        };
        let smc = SmcGains { c: g.c, eta: g.eta };
        let params = Params::default();
        let a = metric(&run(AnyGains::Annsmc(g), PlantKind::Nominal, ScenarioKind::Step, &params)?, "chattering");
        let s = metric(&run(AnyGains::Smc(smc), PlantKind::Nominal, ScenarioKind::Step, &params)?, "chattering");
        ratios.extend((0..3).map(|k| a[k] / s[k]));
    }
    Ok(ratios)
}

const AXES: [&str; 3] = ["roll", "pitch", "yaw"];

/// ANNSMC's and DIPID's metrics with the core's defaults on each case, in
/// [`ScenarioKind::ALL`]'s order (what the claims compare).
fn defaults_annsmc_and_dipid() -> Result<Vec<(Metrics, Metrics)>, Error> {
    let params = Params::default();
    let on = |k, case| run(AnyGains::default_for(k), PlantKind::Nominal, case, &params);
    ScenarioKind::ALL
        .iter()
        .map(|&case| Ok((on(ControllerKind::Annsmc, case)?, on(ControllerKind::Dipid, case)?)))
        .collect()
}

/// ANNSMC against DIPID on the metrics the paper compares (settling time,
/// overshoot, IAE, RMS error, max tracking error) in every case and axis:
/// (comparisons, losses described).
fn annsmc_vs_dipid(pairs: &[(Metrics, Metrics)]) -> (usize, Vec<String>) {
    let mut total = 0;
    let mut losses = Vec::new();
    for (case, (a, d)) in ScenarioKind::ALL.iter().zip(pairs) {
        for (name, label, unit) in [
            ("settling_time", "settles in", " s"),
            ("overshoot", "overshoots by", " %"),
            ("iae", "IAE", " rad·s"),
            ("rms_error", "RMS error", " rad"),
            ("max_tracking_error_pct", "max tracking error", " %"),
        ] {
            let (av, dv) = (metric(a, name), metric(d, name));
            for k in 0..3 {
                total += 1;
                // Not settled (NaN) is the worse of any pair.
                let key = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
                if key(av[k]) > key(dv[k]) {
                    losses.push(format!(
                        "{}: {} {label} {}{unit} against {}{unit}",
                        case.name(),
                        AXES[k],
                        sig3(av[k]),
                        sig3(dv[k])
                    ));
                }
            }
        }
    }
    (total, losses)
}

/// The block between `<!-- qtra:claims -->` and its end marker: the figures
/// of README's "What this says about the paper's claims", each computed here
/// (the Results tables' rows, `tables`, nominal then rigid body, are reused).
fn claims(tables: &[Vec<(ControllerKind, Row)>; 2]) -> Result<String, Error> {
    let params = Params::default();
    let nominal = |k: ControllerKind| &tables[0].iter().find(|(c, _)| *c == k).expect("every controller has a row").1;
    let ratio = nominal(ControllerKind::Annsmc).chattering_roll / nominal(ControllerKind::Smc).chattering_roll;
    let equal = equal_c_eta_chattering_ratios()?;
    let lo = equal.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = equal.iter().copied().fold(0.0, f64::max);
    let tracking = nominal(ControllerKind::Annsmc).tracking_pct;

    // The columns' winners of the nominal table.
    let mut best: Vec<(ControllerKind, &str)> = Vec::new();
    for (col, label) in [
        ("settling", "the fastest settling"),
        ("rms", "the lowest noise error"),
        ("iae", "the lowest disturbance IAE"),
        ("tracking", "the lowest tracking error"),
    ] {
        let mut winner = (f64::INFINITY, ControllerKind::Annsmc);
        for (kind, r) in &tables[0] {
            let kind = *kind;
            let v = match col {
                "settling" => settling(r.settling).1,
                "rms" => r.rms_deg,
                "iae" => r.iae_deg_s,
                _ => r.tracking_pct,
            };
            if v < winner.0 {
                winner = (v, kind);
            }
        }
        best.push((winner.1, label));
    }
    let annsmc_best = best.iter().filter(|(k, _)| *k == ControllerKind::Annsmc).count();
    let others: Vec<String> =
        best.iter().filter(|(k, _)| *k != ControllerKind::Annsmc).map(|(k, l)| format!("{} {l}", k.name())).collect();
    let tuned = if others.is_empty() {
        "With every baseline tuned with the same budget, ANNSMC has the best of all four columns of the nominal table."
            .to_string()
    } else {
        format!(
            "It does **not** beat every baseline once every baseline is tuned with the\n  same budget: \
             ANNSMC has the best of {annsmc_best} of the nominal table's four error columns; {}.",
            others.join(", ")
        )
    };

    let pairs = defaults_annsmc_and_dipid()?;
    let (total, losses) = annsmc_vs_dipid(&pairs);
    let mut sse_dipid_wins = 0;
    let mut sse_cases = 0;
    for (a, d) in &pairs {
        let (av, dv) = (metric(a, "steady_state_error"), metric(d, "steady_state_error"));
        sse_cases += 3;
        sse_dipid_wins += (0..3).filter(|&k| dv[k] < av[k]).count();
    }
    let (da, dd) = &pairs[0]; // the step case
    let (sse_a, sse_d) = (metric(da, "steady_state_error"), metric(dd, "steady_state_error"));
    let (chat_a, chat_d) = (metric(da, "chattering")[0], metric(dd, "chattering")[0]);
    let more = match (chat_a / chat_d).log10().floor() {
        o if o >= 2.0 => format!("{o:.0} orders of magnitude more"),
        _ => format!("{:.1}× as much", chat_a / chat_d),
    };

    // The rigid body: stsmc's yaw, the tuned cnnsmc.
    let rigid = |k, p: &Params| run(qtra_shipped::shipped_gains(k), PlantKind::RigidBody, ScenarioKind::Step, p);
    let step = Scenario::new(ScenarioKind::Step).reference.step_size();
    let yaw_left =
        |p: &Params| rigid(ControllerKind::Stsmc, p).map(|m| 100.0 * metric(&m, "steady_state_error")[2] / step[2]);
    let no_rotor_inertia = Params { rotor_inertia: 0.0, ..params };
    let (yaw_jr, yaw_0) = (yaw_left(&params)?, yaw_left(&no_rotor_inertia)?);
    let cn = rigid(ControllerKind::Cnnsmc, &params)?;
    let sat = metric(&cn, "saturation_fraction");
    let pitch_off = metric(&cn, "steady_state_error")[1].to_degrees();
    let gamma_max = match qtra_shipped::shipped_gains(ControllerKind::Cnnsmc) {
        AnyGains::Cnnsmc(g) => g.gamma.max(),
        _ => unreachable!("the shipped cnnsmc set is a cnnsmc set"),
    };

    let mut flagged = Vec::new();
    for (plant, rows) in PlantKind::ALL.iter().zip(tables) {
        let names: Vec<&str> = rows.iter().filter(|(_, r)| r.growth > GROWTH_FLAG).map(|(k, _)| k.name()).collect();
        if !names.is_empty() {
            flagged.push(format!("{} on the {} plant", names.join(", "), plant.name().replace('_', "-")));
        }
    }
    let flagged = match flagged.len() {
        0 => "No shipped closed loop amplifies a 1e-12 perturbation past 1e-6 in 10 s.".to_string(),
        _ => format!("The shipped loops flagged ⚠ (rounding grows past 1e-6 in 10 s): {}.", flagged.join("; ")),
    };
    // A limit cycle at the torque limit shows as a command pinned to it.
    let cnnsmc_rigid = if sat[0].max(sat[1]) > 0.1 {
        "limit-cycles at the torque limit through the rotor and servo lags"
    } else {
        "holds the step on the rigid body"
    };
    let losses = match losses.len() {
        0 => "in every case and axis".to_string(),
        n => format!("in {} of {total} case-axis comparisons (not: {})", total - n, losses.join("; ")),
    };
    Ok(format!(
        "- ANNSMC chatters far less than plain SMC with sgn switching ({ratio:.2}× here,\n  \
         {lo:.3}–{hi:.3}× at equal c and η over five settings of c, η, λ and ρ,\n  \
         `qtra::results::equal_c_eta_chattering_ratios`), and its tracking\n  \
         error ({tracking:.3} %) stays well below the paper's 1.89 %.\n\
         - {tuned} With hand-picked baselines (the core's\n  \
         defaults) ANNSMC beats DIPID on settling time, overshoot, IAE, RMS error\n  \
         and tracking error {losses}; but DIPID's integral action leaves\n  \
         the smaller steady-state error in {sse_dipid_wins} of the {sse_cases} case-axes (step, roll: dipid\n  \
         {:.1e} rad, annsmc {:.1e} rad), and ANNSMC chatters {more}\n  \
         (step, roll: {} against {} N·m/s).\n\
         - On the rigid body (rotor inertia J_r = {:.0e} kg·m² included: gyroscopic,\n  \
         spin-up and tilt-precession torques, `docs/MODEL.md` §3), stsmc's yaw keeps\n  \
         {yaw_jr:.1} % of the step as error over the last second (through the 50 ms tilt\n  \
         servos; {yaw_0:.1} % without the rotors' inertia), and the tuned cnnsmc\n  \
         (γ up to {gamma_max:.0}) {cnnsmc_rigid}: roll/pitch commands saturated in {:.0} % / {:.0} % of the step case's\n  \
         samples, pitch {pitch_off:.2}° off its 1° step over the last second.\n\
         - {flagged}\n",
        sse_d[0],
        sse_a[0],
        sig3(chat_a),
        sig3(chat_d),
        params.rotor_inertia,
        100.0 * sat[0],
        100.0 * sat[1],
        tuned = tuned,
        cnnsmc_rigid = cnnsmc_rigid,
        more = more,
    ))
}

/// The rigid body on the SOCP allocator against the fast one, every
/// controller and case: README's `<!-- qtra:socp -->` paragraph and
/// BENCHMARKS.md's yaw table (`<!-- qtra:bench-socp-yaw -->`).
pub fn socp_comparison() -> Result<(String, String), Error> {
    let params = Params::default();
    let config = SimConfig::default();
    let (mut fallbacks, mut solves) = (0usize, 0usize);
    // (controller, case, axis, relative IAE change)
    let mut changes: Vec<(ControllerKind, ScenarioKind, usize, f64)> = Vec::new();
    let mut yaw_table = String::from("| | step | noise | disturbance | tracking |\n|---|---|---|---|---|\n");
    for ck in ControllerKind::ALL {
        for case in ScenarioKind::ALL {
            let scenario = Scenario::new(case);
            let mut iae = [[0.0; 3]; 2];
            for (i, which) in [AllocatorKind::Fast, AllocatorKind::Socp].into_iter().enumerate() {
                let plant = qtra_alloc::plant(PlantKind::RigidBody, Some(which), &params, &scenario)?;
                let controller = qtra_shipped::shipped_gains(ck).build(&params.inertia)?;
                let mut sim = Simulation::new(controller, plant, scenario, &params, config)?;
                let mut acc = MetricsAccumulator::new(&scenario, config.dt, sim.steps());
                while let Some(sample) = sim.step() {
                    acc.record(&sample);
                    if which == AllocatorKind::Socp {
                        solves += 1;
                        fallbacks += usize::from(sample.actuators.is_some_and(|a| a.status == AllocStatus::Fallback));
                    }
                }
                iae[i] = metric(&acc.finish(), "iae");
            }
            changes.extend((0..3).map(|k| (ck, case, k, iae[1][k] / iae[0][k] - 1.0)));
            if case == ScenarioKind::Step {
                yaw_table.push_str(&format!("| {} |", ck.name()));
            }
            yaw_table.push_str(&format!(" {:.3e} → {:.3e} |", iae[0][2], iae[1][2]));
        }
        yaw_table.push('\n');
    }
    let roll_pitch: Vec<_> = changes.iter().filter(|c| c.2 < 2).collect();
    let within = roll_pitch.iter().filter(|c| c.3.abs() <= 0.02).count();
    let largest = roll_pitch.iter().max_by(|a, b| a.3.abs().total_cmp(&b.3.abs())).expect("48 cells");
    let yaw: Vec<String> = ControllerKind::ALL
        .iter()
        .map(|&ck| {
            let v: Vec<f64> = changes.iter().filter(|c| c.0 == ck && c.2 == 2).map(|c| 100.0 * c.3).collect();
            let (lo, hi) =
                (v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(f64::NEG_INFINITY, f64::max));
            format!("{} {lo:+.0} to {hi:+.0} %", ck.name())
        })
        .collect();
    let text = format!(
        "With `allocator=\"socp\"` (the clarabel SOCP in the loop instead of the fast\n\
         allocator; `cargo run --release --example metrics_table -- --plant rigid_body\n\
         --allocator socp`) the rigid body flies every controller × scenario with\n\
         {fallbacks} fallbacks to the fast allocator in {solves} solves; roll and pitch IAE stay\n\
         within 2 % of the table above in {within} of {} cells (the largest change {:+.0} %,\n\
         {}'s {} {}); yaw IAE changes by {}.\n",
        roll_pitch.len(),
        100.0 * largest.3,
        largest.0.name(),
        largest.1.name(),
        AXES[largest.2],
        yaw.join(", "),
    );
    Ok((text, yaw_table))
}

/// One design comparison of the ANNSMC defaults: a gain set's metric on a
/// case, nominal plant.
fn annsmc_metric(g: AnnsmcGains, case: ScenarioKind, name: &str) -> Result<[f64; 3], Error> {
    Ok(metric(&run(AnyGains::Annsmc(g), PlantKind::Nominal, case, &Params::default())?, name))
}

/// BENCHMARKS.md §8's table (`<!-- qtra:bench-design -->`): the comparisons
/// behind the hand-picked ANNSMC defaults, each re-measured.
pub fn design_measurements() -> Result<String, Error> {
    use ScenarioKind::{Disturbance, Noise, Step};
    let d = AnnsmcGains::<4>::default();
    let smc = |case, name| {
        run(AnyGains::Smc(SmcGains { c: d.c, eta: d.eta }), PlantKind::Nominal, case, &Params::default())
            .map(|m| metric(&m, name))
    };
    let tau0 = AnnsmcGains { tau_s: Vec3::zeros(), ..d };
    let tau20 = AnnsmcGains { tau_s: Vec3::repeat(0.02), ..d };
    let lambda0 = AnnsmcGains { lambda: Vec3::zeros(), ..d };
    let older = AnnsmcGains { lambda: Vec3::repeat(10.0), gamma: Vec3::repeat(20.0), weights: [[1.0; 4]; 3], ..d };
    let per = |v: [f64; 3], f: &dyn Fn(f64) -> String| v.map(f).join(" / ");
    let ratio = |a: [f64; 3], b: [f64; 3]| [a[0] / b[0], a[1] / b[1], a[2] / b[2]];

    let rms = annsmc_metric(d, Noise, "rms_error_after_1s")?;
    let rms0 = annsmc_metric(tau0, Noise, "rms_error_after_1s")?;
    let rms20 = annsmc_metric(tau20, Noise, "rms_error_after_1s")?;
    let smc_noise_chat = smc(Noise, "chattering")?;
    let chat = ratio(annsmc_metric(d, Noise, "chattering")?, smc_noise_chat);
    let chat20 = ratio(annsmc_metric(tau20, Noise, "chattering")?, smc_noise_chat);
    let settle = annsmc_metric(d, Step, "settling_time")?;
    let settle0 = annsmc_metric(lambda0, Step, "settling_time")?;
    let iae = annsmc_metric(d, Disturbance, "iae")?;
    let iae0 = annsmc_metric(lambda0, Disturbance, "iae")?;
    let step_chat = annsmc_metric(d, Step, "chattering")?;
    let step_chat0 = annsmc_metric(lambda0, Step, "chattering")?;
    let iae_old = annsmc_metric(older, Disturbance, "iae")?;
    let chat_old = ratio(annsmc_metric(older, Noise, "chattering")?, smc_noise_chat);
    let pct = |a: f64, b: f64| format!("{:+.1} %", 100.0 * (a / b - 1.0));
    let x = |v: f64| format!("{v:.2}");
    Ok(format!(
        "| choice | against | effect (roll / pitch / yaw where three) |\n|---|---|---|\n\
         | ṡ filter τ_s = 50 ms | τ_s = 0 (raw difference) | noise-case RMS error after 1 s {}× the default's |\n\
         | τ_s = 50 ms | τ_s = 20 ms | noise-case chattering {} of SMC's against {} with 20 ms; RMS error after 1 s {} (50 ms against 20 ms) |\n\
         | λ = 20 1/s | λ = 0 (`docs/MODEL.md`'s reading) | step settling {} s against {} s with λ = 0; disturbance IAE {}; step chattering {} |\n\
         | λ = 20, γ = 50, W₀ = 1.3 | λ = 10, γ = 20, W₀ = 1 | disturbance IAE {}; noise-case chattering {} of SMC's against {} |\n",
        per(ratio(rms0, rms), &x),
        per(chat, &x),
        per(chat20, &x),
        (0..3).map(|k| pct(rms[k], rms20[k])).collect::<Vec<_>>().join(" / "),
        per(settle, &|v| format!("{v:.2}")),
        per(settle0, &|v| format!("{v:.2}")),
        (0..3).map(|k| pct(iae[k], iae0[k])).collect::<Vec<_>>().join(" / "),
        (0..3).map(|k| pct(step_chat[k], step_chat0[k])).collect::<Vec<_>>().join(" / "),
        (0..3).map(|k| pct(iae[k], iae_old[k])).collect::<Vec<_>>().join(" / "),
        per(chat, &x),
        per(chat_old, &x),
    ))
}

/// Every generated block, freshly computed: (marker name, text) for
/// README.md and for BENCHMARKS.md's non-timing parts.
pub struct Generated {
    /// README.md's blocks.
    pub readme: Vec<(String, String)>,
    /// BENCHMARKS.md's blocks.
    pub benchmarks: Vec<(String, String)>,
}

/// Runs everything the generated blocks cite (a few hundred 10 s closed loops).
pub fn generate() -> Result<Generated, Error> {
    let mut readme = Vec::new();
    let tables = [rows(PlantKind::Nominal)?, rows(PlantKind::RigidBody)?];
    for (plant, rows) in PlantKind::ALL.iter().zip(&tables) {
        readme.push((format!("results-{}", plant.name()), table_of(rows)));
    }
    let (socp, socp_yaw) = socp_comparison()?;
    readme.push(("socp".into(), socp));
    readme.push(("claims".into(), claims(&tables)?));
    let benchmarks = vec![("bench-socp-yaw".into(), socp_yaw), ("bench-design".into(), design_measurements()?)];
    Ok(Generated { readme, benchmarks })
}

/// `readme` with the text between each block's markers replaced by `blocks`;
/// an error names a missing marker.
pub fn apply_blocks(readme: &str, blocks: &[(String, String)]) -> Result<String, String> {
    let mut text = readme.to_string();
    for (name, body) in blocks {
        let (open, close) = block_markers(name);
        let start = text.find(&open).ok_or_else(|| format!("README has no {open}"))? + open.len();
        let end = text[start..].find(&close).ok_or_else(|| format!("README has no {close}"))? + start;
        text.replace_range(start..end, &format!("\n{body}"));
    }
    Ok(text)
}

/// `readme` with every generated block replaced by a fresh run.
pub fn update_readme(readme: &str) -> Result<String, String> {
    apply_blocks(readme, &generate().map_err(|e| e.to_string())?.readme)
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
