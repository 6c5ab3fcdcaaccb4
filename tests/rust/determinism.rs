//! One thread and two threads give bitwise-identical states: every loop is a per-particle
//! gather over a fixed neighbour order, and the only parallel reductions are maxima.
mod common;

#[test]
fn one_and_two_threads_are_bitwise_identical_after_50_steps() {
    let dx = 0.005;
    let mut a = common::small_impact(dx, 1);
    let mut b = common::small_impact(dx, 2);
    assert_eq!(a.threads(), 1);
    assert_eq!(b.threads(), 2);
    a.step_n(50).unwrap();
    b.step_n(50).unwrap();
    assert_eq!(a.time().to_bits(), b.time().to_bits());
    let bits = |v: &[rsph::Vec2]| {
        v.iter()
            .flat_map(|p| [p.x.to_bits(), p.y.to_bits()])
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a.positions()), bits(&b.positions()));
    assert_eq!(bits(&a.velocities()), bits(&b.velocities()));
    let rb = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(rb(&a.densities()), rb(&b.densities()));
    assert_eq!(rb(a.wall_pressure()), rb(b.wall_pressure()));
    // The drop has moved: the comparison is not between two untouched states.
    assert!(a.velocities().iter().any(|v| v.length() > 1.0));
}

/// The exact state of `s`, as a restart would read it back (every `restart` field of the
/// registry, rust/state.rs).
fn saved_state(s: &rsph::Simulation) -> rsph::InitialState {
    s.restart_state()
}

/// Every registered per-particle field of `s` (rust/state.rs), in particle-id order, as bits.
fn field_bits(s: &rsph::Simulation) -> Vec<(&'static str, Vec<Vec<u64>>)> {
    s.fluid_state().field_bits()
}

fn state_bits(s: &rsph::Simulation) -> Vec<u64> {
    let mut out = vec![s.time().to_bits()];
    let (pos, vel, rho) = (s.positions(), s.velocities(), s.densities());
    for i in 0..pos.len() {
        let (p, v) = (pos[i], vel[i]);
        out.extend([p.x.to_bits(), p.y.to_bits(), v.x.to_bits(), v.y.to_bits()]);
        out.push(rho[i].to_bits());
    }
    out
}

#[test]
fn restart_from_state_is_bitwise_identical_to_uninterrupted_run() {
    // The predictor–corrector (the RK4 twin is below).
    let dx = 0.01;
    let pc = |threads| {
        with_integrator(
            &common::small_impact(dx, threads),
            rsph::Integrator::PredictorCorrector,
            threads,
        )
    };
    let mut whole = pc(2);
    whole.step_n(80).unwrap();
    let mut first = pc(2);
    first.step_n(40).unwrap();
    let mut resumed = rsph::Simulation::new(saved_state(&first), first.params().clone()).unwrap();
    resumed.set_clock(first.time(), first.n_steps());
    assert_eq!(resumed.dt().to_bits(), first.dt().to_bits());
    resumed.step_n(40).unwrap();
    assert_eq!(state_bits(&resumed), state_bits(&whole));
}

#[test]
fn neighbour_skin_and_reordering_change_speed_not_results() {
    let dx = 0.01;
    let mut a = common::small_impact(dx, 1);
    let p = rsph::Params {
        reorder_every: 7,
        ..a.params().clone()
    };
    a = rsph::Simulation::new(saved_state(&a), p).unwrap();
    // b: no skin (lists rebuilt at every evaluation) and no storage reordering; a: both.
    let params = rsph::Params {
        neighbor_skin: 0.0,
        reorder_every: 0,
        ..a.params().clone()
    };
    let mut b = rsph::Simulation::new(saved_state(&a), params).unwrap();
    a.step_n(60).unwrap();
    b.step_n(60).unwrap();
    let (rebuilds_a, reuses_a) = a.neighbor_list_stats();
    let (_, reuses_b) = b.neighbor_list_stats();
    assert!(
        reuses_a > 0 && rebuilds_a > 0,
        "the skin run must both reuse and rebuild lists"
    );
    assert_eq!(reuses_b, 0);
    assert!(
        a.reorders() >= 8 && b.reorders() == 0,
        "reorders: {} {}",
        a.reorders(),
        b.reorders()
    );
    assert_eq!(state_bits(&a), state_bits(&b));
}

/// `s`'s state and parameters continued with `integrator` (at its own CFL) on `threads`
/// threads.
fn with_integrator(
    s: &rsph::Simulation,
    integrator: rsph::Integrator,
    threads: usize,
) -> rsph::Simulation {
    let p = rsph::Params {
        integrator,
        threads: Some(threads),
        ..s.params().clone()
    };
    rsph::Simulation::new(saved_state(s), p).unwrap()
}

/// `s`'s state and parameters continued with the RK4 integrator on `threads` threads.
fn with_rk4(s: &rsph::Simulation, threads: usize) -> rsph::Simulation {
    with_integrator(s, rsph::Integrator::Rk4, threads)
}

#[test]
fn rk4_one_and_two_threads_are_bitwise_identical() {
    let dx = 0.01;
    let start = common::small_impact(dx, 1);
    let mut a = with_rk4(&start, 1);
    let mut b = with_rk4(&start, 2);
    let mut pc = with_integrator(&start, rsph::Integrator::PredictorCorrector, 2);
    a.step_n(40).unwrap();
    b.step_n(40).unwrap();
    pc.step_n(40).unwrap();
    assert_eq!(state_bits(&a), state_bits(&b));
    // The RK4 run is not the predictor–corrector run under another name.
    assert_ne!(state_bits(&a), state_bits(&pc));
    assert!(a.velocities().iter().any(|v| v.length() > 1.0));
}

#[test]
fn rk4_restart_from_state_is_bitwise_identical_to_uninterrupted_run() {
    let dx = 0.01;
    let start = common::small_impact(dx, 2);
    let mut whole = with_rk4(&start, 2);
    whole.step_n(60).unwrap();
    let mut first = with_rk4(&start, 2);
    first.step_n(30).unwrap();
    let mut resumed = rsph::Simulation::new(saved_state(&first), first.params().clone()).unwrap();
    resumed.set_clock(first.time(), first.n_steps());
    assert_eq!(resumed.dt().to_bits(), first.dt().to_bits());
    // 30 steps cross two storage reorderings (every 13 steps) and several list rebuilds.
    resumed.step_n(30).unwrap();
    assert_eq!(state_bits(&resumed), state_bits(&whole));
}

#[test]
fn every_neighbour_loop_gives_the_same_bits_on_one_and_two_threads() {
    // Scalar, AVX2 and AVX-512 loops (those this CPU has), each on 1 and 2 threads, with both
    // integrators: one state.
    let dx = 0.01;
    for rk4 in [false, true] {
        let mut reference: Option<Vec<u64>> = None;
        for isa in rsph::lanes::Isa::ALL {
            if !isa.available() {
                eprintln!("this CPU has no {} loop: not checked", isa.name());
                continue;
            }
            for threads in [1, 2] {
                let start = common::small_impact(dx, threads);
                let integrator = if rk4 {
                    rsph::Integrator::Rk4
                } else {
                    rsph::Integrator::PredictorCorrector
                };
                let mut s = with_integrator(&start, integrator, threads);
                s.set_isa(isa).unwrap();
                s.step_n(25).unwrap();
                let bits = state_bits(&s);
                match &reference {
                    None => reference = Some(bits),
                    Some(r) => assert!(
                        *r == bits,
                        "{} loop, {threads} threads, rk4 {rk4}",
                        isa.name()
                    ),
                }
            }
        }
    }
}

/// `s`'s state and parameters continued with `multiply_add = "fused"` on `threads` threads.
fn with_fused(
    s: &rsph::Simulation,
    threads: usize,
    integrator: rsph::Integrator,
) -> rsph::Simulation {
    let p = rsph::Params {
        multiply_add: rsph::MultiplyAdd::Fused,
        integrator,
        threads: Some(threads),
        ..s.params().clone()
    };
    rsph::Simulation::new(saved_state(s), p).unwrap()
}

#[test]
fn fused_multiply_add_gives_one_state_for_every_loop_and_thread_count() {
    // multiply_add = "fused": scalar, AVX2 + FMA and AVX-512 loops (those this CPU runs with
    // it), each on 1 and 2 threads, with both integrators: one state, and not the separate
    // arithmetic's state (the fused operations are in use), close to it (round-off grows
    // over 25 steps but stays far below the flow's scales).
    let dx = 0.01;
    for rk4 in [false, true] {
        let mut reference: Option<Vec<u64>> = None;
        let start = common::small_impact(dx, 1);
        let integrator = if rk4 {
            rsph::Integrator::Rk4
        } else {
            rsph::Integrator::PredictorCorrector
        };
        let mut separate = with_integrator(&start, integrator, 1);
        separate.step_n(25).unwrap();
        for isa in rsph::lanes::Isa::ALL {
            if !isa.available_for(true) {
                eprintln!("this CPU has no fused {} loop: not checked", isa.name());
                continue;
            }
            for threads in [1, 2] {
                let mut s = with_fused(&start, threads, integrator);
                assert_eq!(s.isa(), rsph::lanes::Isa::detect_for(true));
                s.set_isa(isa).unwrap();
                s.step_n(25).unwrap();
                let bits = state_bits(&s);
                match &reference {
                    None => {
                        assert_ne!(bits, state_bits(&separate), "fused changed no bit");
                        let (a, b) = (s.velocities(), separate.velocities());
                        let dv = a
                            .iter()
                            .zip(&b)
                            .map(|(x, y)| (*x - *y).length())
                            .fold(0.0, f64::max);
                        let vmax = b.iter().map(|v| v.length()).fold(0.0, f64::max);
                        // Round-off amplified by 25 steps of a chaotic flow: far below 1e-6
                        // of the largest speed (measured ~1e-12); a wrong term is O(1).
                        assert!(dv < 1e-6 * vmax, "fused vs separate: {dv} of {vmax}");
                        reference = Some(bits);
                    }
                    Some(r) => assert!(
                        *r == bits,
                        "fused {} loop, {threads} threads, rk4 {rk4}",
                        isa.name()
                    ),
                }
            }
        }
    }
}

/// The field registry drives the id-order output, the restart and the by-name copies: a
/// registered field that one of them misses fails here. A run that reorders its storage (every
/// 7 steps) against one that never does: every field equal in id order (id-order output and
/// reordering); a restart from `restart_state` equal in every field, derived ones included,
/// before and after stepping on (restart); `field(python name)` equal to the id-order field
/// (the Python copies read it).
#[test]
fn every_registered_field_survives_reordering_output_and_restart() {
    use rsph::state::{FieldValues, FluidState};
    let dx = 0.01;
    let start = common::small_impact(dx, 2);
    let with = |every: u64| {
        let p = rsph::Params {
            reorder_every: every,
            ..start.params().clone()
        };
        rsph::Simulation::new(saved_state(&start), p).unwrap()
    };
    let (mut a, mut b) = (with(7), with(0));
    a.step_n(30).unwrap();
    b.step_n(30).unwrap();
    assert!(a.reorders() >= 4 && b.reorders() == 0);
    let fa = field_bits(&a);
    assert_eq!(
        fa.iter().map(|(n, _)| *n).collect::<Vec<_>>(),
        FluidState::<2>::FIELDS
    );
    let n = a.positions().len();
    for ((name, x), (_, y)) in fa.iter().zip(&field_bits(&b)) {
        assert_eq!(x.len(), n, "{name}: one value per particle");
        assert!(x == y, "{name}: id-order output differs after reordering");
    }
    // Restart: every registered field, the derived ones recomputed, bit for bit.
    let mut resumed = rsph::Simulation::new(a.restart_state(), a.params().clone()).unwrap();
    resumed.set_clock(a.time(), a.n_steps());
    for ((name, x), (_, y)) in fa.iter().zip(&field_bits(&resumed)) {
        assert!(x == y, "{name}: not restored by a restart");
    }
    a.step_n(10).unwrap();
    resumed.step_n(10).unwrap();
    for ((name, x), (_, y)) in field_bits(&a).iter().zip(&field_bits(&resumed)) {
        assert!(x == y, "{name}: differs 10 steps after a restart");
    }
    // By-name copies (what rsph._core.Simulation.<name> returns).
    let state = a.fluid_state();
    for info in FluidState::<2>::INFO {
        let got = a.field(info.python).expect(info.python);
        let want = state
            .column(info.name)
            .unwrap()
            .gathered(&(0..n as u32).collect::<Vec<_>>());
        assert_eq!(got, want, "{}", info.python);
        match got {
            FieldValues::Scalar(v) => assert_eq!(v.len(), n),
            FieldValues::Vector(v) => assert_eq!(v.len(), n),
        }
    }
    assert!(a.field("no_such_field").is_none());
}
