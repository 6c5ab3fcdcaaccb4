//! Throughput of the full step on a single-drop case (tank 2 m × 1 m, drop d = 0.2 m at
//! (1.0, 1.5)), printed as particle-steps per second. Not a criterion bench: a quick number for
//! before/after comparisons while optimising. Settings via environment variables:
//! `RSPH_DX` (0.01), `RSPH_H` (2.0), `RSPH_THREADS` (1,2), `RSPH_STEPS` (100).
use rsph::{InitialState, Params, Real, Simulation, Vec2};
use std::time::Instant;

fn single_drop(dx: Real, h_factor: Real, threads: usize) -> Simulation {
    let layers = (2.0 * h_factor).ceil() as i64;
    let (w, d) = (2.0, 1.0);
    let nx = (w / dx).round() as i64;
    let ny = (d / dx).round() as i64;
    let nyw = (1.8 / dx).round() as i64;
    let mut fluid = Vec::new();
    let mut pressure = Vec::new();
    for i in 0..nx {
        for j in 0..ny {
            let p = Vec2::new((i as Real + 0.5) * dx, (j as Real + 0.5) * dx);
            fluid.push(p);
            pressure.push(1000.0 * 9.81 * (d - p.y));
        }
    }
    let r = 0.1;
    let n = (2.0 * r / dx).ceil() as i64 + 2;
    let mut vel = vec![Vec2::ZERO; fluid.len()];
    for i in -n..n {
        for j in -n..n {
            let p = Vec2::new((i as Real + 0.5) * dx, (j as Real + 0.5) * dx);
            if p.length() <= r {
                fluid.push(Vec2::new(1.0, 1.5) + p);
                pressure.push(0.0);
                vel.push(Vec2::ZERO);
            }
        }
    }
    let mut walls = Vec::new();
    for k in 0..layers {
        for j in -layers..nyw {
            let y = (j as Real + 0.5) * dx;
            walls.push(Vec2::new(-(k as Real + 0.5) * dx, y));
            walls.push(Vec2::new(w + (k as Real + 0.5) * dx, y));
        }
        for i in 0..nx {
            walls.push(Vec2::new((i as Real + 0.5) * dx, -(k as Real + 0.5) * dx));
        }
    }
    Simulation::new(
        InitialState {
            fluid_positions: fluid,
            wall_positions: walls,
            fluid_velocities: vel,
            fluid_pressure: pressure,
            ..InitialState::default()
        },
        Params { dx, c0: 31.3, h_factor, threads: Some(threads), ..Params::default() },
    )
    .expect("valid case")
}

fn main() {
    let env = |k: &str, d: &str| std::env::var(k).unwrap_or_else(|_| d.to_string());
    let dx: Real = env("RSPH_DX", "0.01").parse().unwrap();
    let hf: Real = env("RSPH_H", "2.0").parse().unwrap();
    let steps: u64 = env("RSPH_STEPS", "100").parse().unwrap();
    for t in env("RSPH_THREADS", "1,2").split(',') {
        let threads: usize = t.parse().unwrap();
        let mut sim = single_drop(dx, hf, threads);
        sim.step_n(steps / 5 + 1).unwrap();
        let before = sim.stage_times();
        let t0 = Instant::now();
        sim.step_n(steps).unwrap();
        let el = t0.elapsed().as_secs_f64();
        let after = sim.stage_times();
        let n = sim.positions().len() + sim.wall_positions().len();
        println!(
            "dx={dx} h/dx={hf} threads={threads} particles={n} steps={steps}: {:.3} M particle-steps/s \
             | neighbors {:.3}s walls {:.3}s gradient {:.3}s forces {:.3}s integration {:.3}s | {} B/particle",
            n as f64 * steps as f64 / el / 1e6,
            after.neighbors - before.neighbors,
            after.walls - before.walls,
            after.gradient - before.gradient,
            after.forces - before.forces,
            after.integration - before.integration,
            sim.heap_bytes() / n,
        );
    }
}
