//! Throughput of the full step on a single-drop case (tank 2 m × 1 m, drop d = 0.2 m at
//! (1.0, 1.5)), printed as particle-steps per second. Not a criterion bench: a quick number for
//! before/after comparisons while optimising. Settings via environment variables:
//! `RSPH_DX` (0.01), `RSPH_H` (2.0), `RSPH_THREADS` (1,2), `RSPH_STEPS` (100), `RSPH_SKIN`
//! (neighbour skin as a fraction of 2h; default 0.1), `RSPH_SHUFFLE` (set: shuffle the fluid
//! order first), `RSPH_REORDER` (storage reordering interval in steps; 0 = never), `RSPH_DROP_V` (initial drop
//! velocity [m/s], e.g. -2.8 for the impact speed), `RSPH_ISA` (neighbour loop: avx512, avx2
//! or scalar; default the fastest this CPU runs), `RSPH_INTEGRATOR` (predictor_corrector or
//! rk4), `RSPH_SHIFTING` (none or sun2017; the shift's sums are in "gradient", its application in
//! "integration"), `RSPH_MULTIPLY_ADD` (separate or fused: the `multiply_add` parameter; fused
//! changes the state checksum, set it before `RSPH_ISA` picks a loop).
mod common;
use common::single_drop;
use rsph::{Real, Selector};
use std::time::Instant;

fn main() {
    let env = |k: &str, d: &str| std::env::var(k).unwrap_or_else(|_| d.to_string());
    let dx: Real = env("RSPH_DX", "0.01").parse().unwrap();
    let hf: Real = env("RSPH_H", "2.0").parse().unwrap();
    let steps: u64 = env("RSPH_STEPS", "100").parse().unwrap();
    for t in env("RSPH_THREADS", "1,2").split(',') {
        let threads: usize = t.parse().unwrap();
        let mut sim = single_drop(dx, hf, threads);
        if let Ok(skin) = std::env::var("RSPH_SKIN") {
            sim = sim.with_neighbor_skin(skin.parse().unwrap());
        }
        if std::env::var("RSPH_SHUFFLE").is_ok() || std::env::var("RSPH_REORDER").is_ok() {
            // Rebuild with a shuffled fluid order (worst-case memory layout) and/or another
            // reordering interval, from the same state.
            let n = sim.positions().len();
            let mut order: Vec<usize> = (0..n).collect();
            if std::env::var("RSPH_SHUFFLE").is_ok() {
                let mut x: u64 = 0x9E3779B97F4A7C15;
                for i in (1..n).rev() {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    order.swap(i, (x % (i as u64 + 1)) as usize);
                }
            }
            let (p, v, r, m) = (
                sim.positions(),
                sim.velocities(),
                sim.densities(),
                sim.masses(),
            );
            let mut params = sim.params().clone();
            if let Ok(every) = std::env::var("RSPH_REORDER") {
                params.reorder_every = every.parse().unwrap();
            }
            sim = rsph::Simulation::new(
                rsph::InitialState::<2> {
                    fluid_positions: order.iter().map(|&i| p[i]).collect(),
                    wall_positions: sim.wall_positions().to_vec(),
                    fluid_velocities: order.iter().map(|&i| v[i]).collect(),
                    fluid_masses: order.iter().map(|&i| m[i]).collect(),
                    fluid_densities: order.iter().map(|&i| r[i]).collect(),
                    ..Default::default()
                },
                params,
            )
            .unwrap();
        }
        if let Ok(name) = std::env::var("RSPH_INTEGRATOR") {
            let params = rsph::Params {
                integrator: rsph::Integrator::parse(&name).expect("RSPH_INTEGRATOR"),
                ..sim.params().clone()
            };
            sim = rsph::Simulation::new(
                rsph::InitialState::<2> {
                    fluid_positions: sim.positions(),
                    wall_positions: sim.wall_positions().to_vec(),
                    fluid_velocities: sim.velocities(),
                    fluid_masses: sim.masses(),
                    fluid_densities: sim.densities(),
                    ..Default::default()
                },
                params,
            )
            .unwrap();
        }
        if let Ok(name) = std::env::var("RSPH_SHIFTING") {
            let params = rsph::Params {
                shifting: rsph::Shifting::parse(&name).expect("RSPH_SHIFTING"),
                ..sim.params().clone()
            };
            sim = rsph::Simulation::new(
                rsph::InitialState {
                    fluid_positions: sim.positions(),
                    wall_positions: sim.wall_positions().to_vec(),
                    fluid_velocities: sim.velocities(),
                    fluid_masses: sim.masses(),
                    fluid_densities: sim.densities(),
                    ..Default::default()
                },
                params,
            )
            .unwrap();
        }
        if let Ok(name) = std::env::var("RSPH_MULTIPLY_ADD") {
            let params = rsph::Params {
                multiply_add: rsph::MultiplyAdd::parse(&name)
                    .expect("RSPH_MULTIPLY_ADD: separate or fused"),
                ..sim.params().clone()
            };
            sim = rsph::Simulation::new(
                rsph::InitialState {
                    fluid_positions: sim.positions(),
                    wall_positions: sim.wall_positions().to_vec(),
                    fluid_velocities: sim.velocities(),
                    fluid_masses: sim.masses(),
                    fluid_densities: sim.densities(),
                    ..Default::default()
                },
                params,
            )
            .unwrap();
        }
        if let Ok(name) = std::env::var("RSPH_ISA") {
            let isa = rsph::lanes::Isa::parse(&name).expect("RSPH_ISA: avx512, avx2 or scalar");
            sim.set_isa(isa).unwrap();
        }
        sim.step_n(steps / 5 + 1).unwrap();
        let before = sim.stage_times();
        let t0 = Instant::now();
        sim.step_n(steps).unwrap();
        let el = t0.elapsed().as_secs_f64();
        let after = sim.stage_times();
        let n = sim.positions().len() + sim.wall_positions().len();
        let (rebuilds, reuses) = sim.neighbor_list_stats();
        let reorders = sim.reorders();
        println!(
            "{} loop, multiply_add {}; lists rebuilt {rebuilds}, reused {reuses}, reorders {reorders}; dx={dx} h/dx={hf} threads={threads} particles={n} steps={steps}: {:.3} M particle-steps/s \
             | neighbors {:.3}s walls {:.3}s gradient {:.3}s forces {:.3}s integration {:.3}s | {} B/particle | state {:016x}",
            sim.isa().name(),
            sim.params().multiply_add,
            n as f64 * steps as f64 / el / 1e6,
            after.neighbors - before.neighbors,
            after.walls - before.walls,
            after.gradient - before.gradient,
            after.forces - before.forces,
            after.integration - before.integration,
            sim.heap_bytes() / n,
            state_checksum(&sim),
        );
    }
}

/// FNV-1a hash of the bits of every fluid position, velocity and density (in particle-id
/// order): equal hashes across commits or settings mean bitwise-identical results.
fn state_checksum(sim: &rsph::Simulation) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    let mut eat = |x: Real| {
        for b in x.to_bits().to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x100000001b3);
        }
    };
    for (p, (v, r)) in sim
        .positions()
        .iter()
        .zip(sim.velocities().iter().zip(sim.densities()))
    {
        eat(p.x);
        eat(p.y);
        eat(v.x);
        eat(v.y);
        eat(r);
    }
    h
}
