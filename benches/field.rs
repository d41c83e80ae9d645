//! Field robustness (issue 13): the simulator's traces with the deviations of real drives, through
//! the monitor with the default parameters and with what `camgen tune` chooses.
//!
//! `cargo bench --bench field` (no criterion, nothing timed). Per deviation and seed 1..=5: a
//! healthy trace and a faulty one, 25 buffers of 10000 samples each, the faulty one's poles moving
//! 0.9 -> 0.8 from buffer 15 (sample 150000). With R = 10, each trace gives 15 compared models:
//! 75 healthy ones over the five seeds, and 50 faulty ones (buffers 15..24 of the faulty traces).
//! Columns: healthy models above Th, faulty models not above Th (a buffer without a model counts
//! as missed). Where `camgen tune` refuses (a blind suitability finding) its cell says `refused`
//! (with the number of seeds when not all refused) and the line below gives what the
//! configuration written with `--force` would count. `CAMGEN_FIELD_SEEDS` and
//! `CAMGEN_FIELD_FIRST_SEED` change the number of seeds and the first.

use camgen::analyze::tune::{Config, Evaluation, Tuning, evaluate, run_buffers_for, tune};
use camgen::analyze::{order, suitability};
use camgen::params::{GenArgs, Params};
use camgen::plan::Plan;
use camgen::sim::{
    Deviations, Fault, Quantize, Ripple, Standstill, Trace, ar_from_poles, paper_config,
};

/// Buffers per trace, buffer length, first faulty buffer.
const BUFFERS: usize = 25;
const N: usize = 10_000;
const FAULT_BUFFER: usize = 15;

struct Case {
    name: &'static str,
    dev: Deviations,
    speed: f64,
}

fn traces(case: &Case, seed: u64) -> (Trace, Trace) {
    let make = |fault: bool| {
        let mut cfg = paper_config(seed);
        cfg.samples = BUFFERS * N;
        cfg.master_speed_deg_s = case.speed;
        if fault {
            cfg.fault = Some(Fault {
                start: FAULT_BUFFER * N,
                ar: ar_from_poles(&[(0.8, 0.7 * std::f64::consts::PI)]),
            });
        }
        let mut t = cfg.generate().expect("valid trace");
        case.dev.apply(&cfg, &mut t);
        t
    };
    (make(false), make(true))
}

fn cases() -> Vec<Case> {
    // The ideal torque's peak, for the converter's range (10x the ideal amplitude).
    let ideal = paper_config(0).generate().expect("valid").ideal;
    let peak = ideal.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let adc = |bits| Deviations {
        quantize: Some(Quantize {
            bits,
            range: 10.0 * peak,
        }),
        ..Default::default()
    };
    let ripple = |harmonic, amplitude| Deviations {
        ripple: vec![Ripple {
            harmonic,
            amplitude,
        }],
        ..Default::default()
    };
    let noise = |std| Deviations {
        white_noise: std,
        ..Default::default()
    };
    let base = 1440.0;
    let c = |name, dev| Case {
        name,
        dev,
        speed: base,
    };
    vec![
        c("ideal", Deviations::default()),
        c(
            "offset 1 N m",
            Deviations {
                offset: 1.0,
                ..Default::default()
            },
        ),
        c(
            "drift 1e-5 N m/sample",
            Deviations {
                drift: 1e-5,
                ..Default::default()
            },
        ),
        c("sine 1st cam harmonic 1 %", ripple(1.0, 0.01)),
        c("sine 2nd cam harmonic 1 %", ripple(2.0, 0.01)),
        Case {
            name: "speed +2 %",
            dev: Deviations::default(),
            speed: base * 1.02,
        },
        Case {
            name: "speed -2 %",
            dev: Deviations::default(),
            speed: base * 0.98,
        },
        c("white noise 1e-4", noise(1e-4)),
        c("white noise 2e-4", noise(2e-4)),
        c(
            "no boundary",
            Deviations {
                no_boundary: true,
                ..Default::default()
            },
        ),
        c(
            "no boundary + white noise 1e-4",
            Deviations {
                no_boundary: true,
                white_noise: 1e-4,
                ..Default::default()
            },
        ),
        c("16-bit, +-10x", adc(16)),
        c("14-bit, +-10x", adc(14)),
        c("12-bit, +-10x", adc(12)),
        c("ripple 40th harmonic 0.1 %", ripple(40.0, 0.001)),
        c(
            "standstill 3000 in buffer 12",
            Deviations {
                standstill: Some(Standstill {
                    from: 121_000,
                    samples: 3000,
                }),
                ..Default::default()
            },
        ),
    ]
}

/// The configurations compared, per seed: the defaults; the defaults with the gate (G = 8), what
/// the gate alone buys; what `analyze --suggest-order`
/// proposes (order and psi on the defaults); `camgen tune` on this seed's healthy trace; and
/// `camgen tune` on another seed's healthy trace (seed + 100), an out-of-sample check. The last
/// two are the configurations `--force` writes; the flags say whether tune refused them.
fn configs(case: &Case, seed: u64, h: &Trace) -> ([Config; 5], [bool; 2]) {
    let defaults = Config {
        params: Params::defaults(),
        gate: None,
    };
    let plan = Plan::new(&defaults.params);
    let suit = suitability::assess(&plan, &h.torque, &h.boundary);
    let rep = order::suggest(&plan, &h.torque, &h.boundary, &suit).expect("enough rows");
    let mut suggested = defaults.clone();
    suggested.params = GenArgs {
        order: Some(rep.best_order as i64),
        psi: Some(rep.psi),
        ..GenArgs::default()
    }
    .resolve()
    .expect("a suggested order and psi are in range");
    let tuned = |t: &Trace| -> Tuning {
        tune(&GenArgs::default(), &t.torque, &t.boundary, 0.001).expect("tune runs")
    };
    let (mine, other) = (tuned(h), tuned(&traces(case, seed + 100).0));
    let refused = [mine.suitability.blind, other.suitability.blind];
    let gated = Config {
        params: Params::defaults(),
        gate: Some(suitability::GATE),
    };
    (
        [defaults, gated, suggested, mine.config, other.config],
        refused,
    )
}

fn main() {
    let seeds: u64 = std::env::var("CAMGEN_FIELD_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    // Seeds 1..=5 reproduce the table exactly (53/75 and 15/50 without boundaries,
    // 38/75 for 16 bits).
    let first: u64 = std::env::var("CAMGEN_FIELD_FIRST_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let names = [
        "defaults",
        "defaults + gate",
        "suggest-order",
        "tune",
        "tune (other seed)",
    ];
    println!(
        "healthy models above Th / faulty models missed, seeds {first}..={}; {}",
        first + seeds - 1,
        names.join(" | ")
    );
    let mut head = format!("{:<32}", "deviation");
    for n in names {
        head.push_str(&format!(" {n:>17}"));
    }
    println!("{head}");
    for case in cases() {
        let mut total = [Evaluation::default(); 5];
        let mut refusals = [0usize; 2];
        let mut choice = String::new();
        // The NRMSE of tune's compared models, healthy and faulty, over the seeds.
        let (mut healthy_nrmse, mut faulty_nrmse) = (Vec::new(), Vec::new());
        for seed in first..first + seeds {
            let (h, f) = traces(&case, seed);
            let (cfgs, refused) = configs(&case, seed, &h);
            for (n, r) in refusals.iter_mut().zip(refused) {
                *n += r as usize;
            }
            if seed == first {
                let p = &cfgs[3].params;
                let plan = Plan::new(&Params::defaults());
                let v = suitability::assess(&plan, &h.torque, &h.boundary).verdict;
                choice = format!(
                    "    seed {seed}: {}; suggest-order n = {}, psi = {:.2e}; tune n = {}, psi = {:.2e}, Th = {}, gate {}",
                    v.word(),
                    cfgs[2].params.order(),
                    cfgs[2].params.psi(),
                    p.order(),
                    p.psi(),
                    p.threshold(),
                    cfgs[3].gate.map_or("off".into(), |g| format!("G = {g}"))
                );
            }
            let tuned = &cfgs[3];
            let plan = Plan::new(&tuned.params);
            let compared = |t: &Trace, from: usize| -> Vec<f64> {
                run_buffers_for(&plan, tuned.gate, &t.torque, &t.boundary)
                    .buffers
                    .iter()
                    .enumerate()
                    .filter(|(k, b)| b.compared && *k >= from)
                    .map(|(_, b)| b.nrmse.unwrap_or(f64::NAN))
                    .collect()
            };
            healthy_nrmse.extend(compared(&h, 0));
            faulty_nrmse.extend(compared(&f, FAULT_BUFFER));
            for (t, cfg) in total.iter_mut().zip(&cfgs) {
                t.add(&evaluate(
                    cfg,
                    (&h.torque, &h.boundary),
                    (&f.torque, &f.boundary),
                    FAULT_BUFFER,
                ));
            }
        }
        let counts = |t: &Evaluation| {
            format!(
                "{}/{} {}/{}",
                t.healthy_above, t.healthy, t.faulty_missed, t.faulty
            )
        };
        let mut line = format!("{:<32}", case.name);
        for (k, t) in total.iter().enumerate() {
            let cell = match k.checked_sub(3).map(|i| refusals[i]) {
                Some(0) | None => counts(t),
                Some(r) if r as u64 == seeds => "refused".into(),
                Some(r) => format!("refused {r}/{seeds}"),
            };
            line.push_str(&format!(" {cell:>17}"));
        }
        println!("{line}");
        println!("{choice}");
        if refusals.iter().any(|&r| r > 0) {
            println!(
                "    tune refused on {} of {seeds} seeds, tune (other seed) on {}; the configurations --force writes: tune {}, tune (other seed) {}",
                refusals[0],
                refusals[1],
                counts(&total[3]),
                counts(&total[4])
            );
        }
        let q = |v: &mut Vec<f64>, at: f64| {
            v.sort_by(f64::total_cmp);
            v.get(((v.len() - 1) as f64 * at).round() as usize)
                .copied()
                .unwrap_or(f64::NAN)
        };
        println!(
            "    tune's NRMSE: healthy median {:.3}, 95 % {:.3}, max {:.3}; faulty min {:.3}, 5 % {:.3}, median {:.3}",
            q(&mut healthy_nrmse, 0.5),
            q(&mut healthy_nrmse, 0.95),
            q(&mut healthy_nrmse, 1.0),
            q(&mut faulty_nrmse, 0.0),
            q(&mut faulty_nrmse, 0.05),
            q(&mut faulty_nrmse, 0.5)
        );
    }
}
