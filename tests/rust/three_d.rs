//! The solver in 3D: the same generic implementation as 2D, instantiated for `N = 3`
//! (`Simulation<3>`), tested through the public API: a hydrostatic box tank (pressure against
//! `ρ0 g (H − y)`, no particle through a wall face), bitwise determinism for 1 and 2 threads,
//! for a restart from the state, and for every neighbour loop (scalar, AVX2, AVX-512 where the
//! CPU has them), the lane sums of the passes in 3D bit for bit, and the dimension checks of
//! the parameters.
use rand::{rngs::SmallRng, Rng, SeedableRng};
use rsph::dim::Dims;
use rsph::forces::{FluidForceTerms, GradientTerms, Packed};
use rsph::kernel::{Kernel, WendlandC2};
use rsph::lanes::{self, Isa};
use rsph::math::Vec3;
use rsph::params::{Domain, Gravity, Zone};
use rsph::physics::density_diffusion::Antuono;
use rsph::physics::equation_of_state::LinearEos;
use rsph::physics::viscosity::Artificial;
use rsph::{InitialState, Params, Real, Simulation};
use std::marker::PhantomData;

/// A box tank: water `w × depth × l` on the `(i + ½) dx` lattice (x, y, z; y up), `layers`
/// wall layers below it and around its four sides (x = 0, w and z = 0, l), the side walls up
/// to `wall_top`.
fn tank3(
    w: Real,
    depth: Real,
    l: Real,
    dx: Real,
    layers: i64,
    wall_top: Real,
) -> (Vec<Vec3>, Vec<Vec3>) {
    let (nx, ny, nz) = (
        (w / dx).round() as i64,
        (depth / dx).round() as i64,
        (l / dx).round() as i64,
    );
    let nyw = (wall_top / dx).round() as i64;
    let at = |i: i64, j: i64, k: i64| {
        Vec3::new(
            (i as Real + 0.5) * dx,
            (j as Real + 0.5) * dx,
            (k as Real + 0.5) * dx,
        )
    };
    let mut fluid = Vec::new();
    let mut walls = Vec::new();
    for i in -layers..nx + layers {
        for j in -layers..nyw {
            for k in -layers..nz + layers {
                let inside = (0..nx).contains(&i) && (0..nz).contains(&k) && j >= 0;
                if !inside {
                    walls.push(at(i, j, k));
                } else if j < ny {
                    fluid.push(at(i, j, k));
                }
            }
        }
    }
    (fluid, walls)
}

/// A small 3D impact: a 0.2 × 0.1 × 0.2 m pool and a sphere of diameter 0.08 m falling at
/// 1.5 m/s onto its centre, dx = 0.02, storage reordered every 7 steps.
fn small_impact_3d(threads: usize) -> Simulation<3> {
    small_impact_3d_with(threads, false)
}

/// [`small_impact_3d`], with particle shifting and its first-order correction when `shift`.
fn small_impact_3d_with(threads: usize, shift: bool) -> Simulation<3> {
    let dx = 0.02;
    let (mut fluid, walls) = tank3(0.2, 0.1, 0.2, dx, 4, 0.3);
    let n_pool = fluid.len();
    let r = 0.04;
    let c = Vec3::new(0.1, 0.17, 0.1);
    for i in -3..3 {
        for j in -3..3 {
            for k in -3..3 {
                let p = Vec3::new(
                    (i as Real + 0.5) * dx,
                    (j as Real + 0.5) * dx,
                    (k as Real + 0.5) * dx,
                );
                if p.length() <= r {
                    fluid.push(c + p);
                }
            }
        }
    }
    let pressure: Vec<Real> = fluid
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if i < n_pool {
                1000.0 * 9.81 * (0.1 - p.y)
            } else {
                0.0
            }
        })
        .collect();
    let velocities: Vec<Vec3> = (0..fluid.len())
        .map(|i| {
            if i < n_pool {
                Vec3::ZERO
            } else {
                Vec3::new(0.0, -1.5, 0.0)
            }
        })
        .collect();
    Simulation::new(
        InitialState::<3> {
            fluid_positions: fluid,
            wall_positions: walls,
            fluid_velocities: velocities,
            fluid_pressure: pressure,
            ..Default::default()
        },
        Params {
            dx,
            c0: 20.0,
            threads: Some(threads),
            reorder_every: 7,
            shifting: if shift {
                rsph::params::Shifting::Sun2017
            } else {
                rsph::params::Shifting::None
            },
            shifting_correction: shift,
            ..Params::default()
        },
    )
    .expect("valid 3D case")
}

/// Every bit of the state (time, positions, velocities, densities, wall pressure).
fn state_bits(s: &Simulation<3>) -> Vec<u64> {
    let mut out = vec![s.time().to_bits()];
    for (p, (v, r)) in s
        .positions()
        .iter()
        .zip(s.velocities().iter().zip(s.densities()))
    {
        out.extend(p.to_array().map(Real::to_bits));
        out.extend(v.to_array().map(Real::to_bits));
        out.push(r.to_bits());
    }
    out.extend(s.wall_pressure().iter().map(|p| p.to_bits()));
    out
}

#[test]
fn one_and_two_threads_are_bitwise_identical_in_3d() {
    let mut a = small_impact_3d(1);
    let mut b = small_impact_3d(2);
    a.step_n(30).unwrap();
    b.step_n(30).unwrap();
    assert!(a.reorders() >= 4, "the run must cross reorderings");
    assert_eq!(state_bits(&a), state_bits(&b));
    // The drop has hit the pool: the comparison is not between two untouched states.
    let hit = a.wall_pressure().iter().cloned().fold(0.0, Real::max);
    assert!(hit > 0.0 && a.velocities().iter().any(|v| v.length() > 1.0));
}

#[test]
fn restart_from_state_is_bitwise_identical_in_3d() {
    let mut whole = small_impact_3d(2);
    whole.step_n(24).unwrap();
    let mut first = small_impact_3d(2);
    first.step_n(12).unwrap();
    let saved = InitialState::<3> {
        fluid_positions: first.positions(),
        wall_positions: first.wall_positions().to_vec(),
        fluid_velocities: first.velocities(),
        fluid_masses: first.masses(),
        fluid_densities: first.densities(),
        ..Default::default()
    };
    let mut resumed = Simulation::new(saved, first.params().clone()).unwrap();
    resumed.set_clock(first.time(), first.n_steps());
    resumed.step_n(12).unwrap();
    assert_eq!(state_bits(&whole), state_bits(&resumed));
}

#[test]
fn every_neighbour_loop_gives_the_same_bits_in_3d() {
    let isas: Vec<Isa> = Isa::ALL.into_iter().filter(|i| i.available()).collect();
    if !Isa::Avx512.available() {
        eprintln!("no AVX-512F on this CPU: its loop is not checked here");
    }
    let mut reference: Option<Vec<u64>> = None;
    for isa in isas {
        let mut s = small_impact_3d(2);
        s.set_isa(isa).unwrap();
        s.step_n(15).unwrap();
        let bits = state_bits(&s);
        match &reference {
            None => reference = Some(bits),
            Some(r) => assert!(*r == bits, "{} differs", isa.name()),
        }
    }
}

/// Particle shifting in 3D (the same generic pass: 6 + 3 + 3 sums, 24 with the correction,
/// six 4-wide groups in the vector loops) moves the particles, and stays bitwise identical for
/// 1 and 2 threads and for every neighbour loop.
#[test]
fn shifting_in_3d_is_bitwise_for_threads_and_loops() {
    let mut plain = small_impact_3d_with(2, false);
    plain.step_n(10).unwrap();
    let mut reference: Option<Vec<u64>> = None;
    for threads in [1, 2] {
        for isa in Isa::ALL.into_iter().filter(|i| i.available()) {
            let mut s = small_impact_3d_with(threads, true);
            s.set_isa(isa).unwrap();
            s.step_n(10).unwrap();
            let bits = state_bits(&s);
            match &reference {
                None => reference = Some(bits),
                Some(r) => assert!(*r == bits, "{threads} threads, {} differs", isa.name()),
            }
        }
    }
    assert!(
        reference.unwrap() != state_bits(&plain),
        "the shift must move something"
    );
}

/// 3D records on a jittered lattice with random fields, and lists of every record within
/// 1.3 × the support (so some entries lie outside it, as the Verlet skin leaves them).
#[test]
fn lane_sums_equal_scalar_sums_bit_for_bit_in_3d() {
    let dx = 0.01;
    let k = <WendlandC2<Dims<3>> as Kernel<Dims<3>>>::new(2.0 * dx);
    let mut rng = SmallRng::seed_from_u64(11);
    let mut rec: Vec<Packed<3>> = Vec::new();
    for i in 0..9 {
        for j in 0..9 {
            for l in 0..9 {
                let mut u = || rng.random::<Real>() - 0.5;
                rec.push(Packed {
                    pos: Vec3::new(
                        i as Real * dx + 0.4 * dx * u(),
                        j as Real * dx + 0.4 * dx * u(),
                        l as Real * dx + 0.4 * dx * u(),
                    ),
                    vel: Vec3::new(u(), u(), u()),
                    half_grad: Vec3::new(100.0 * u(), 100.0 * u(), 100.0 * u()),
                    rho: 1000.0 + 10.0 * u(),
                    vol: dx * dx * dx * (1.0 + 0.1 * u()),
                });
            }
        }
    }
    let r2max = 1.69 * k.support_sq();
    let eos = LinearEos {
        c0: 30.0,
        rho0: 1000.0,
    };
    let visc = Artificial::new(0.02, k.h(), eos.c0, eos.rho0);
    let vector: Vec<Isa> = Isa::ALL
        .into_iter()
        .filter(|&i| i != Isa::Scalar && i.available())
        .collect();
    let mut lengths_mod_8 = [0usize; 8];
    for (i, me) in rec.iter().enumerate() {
        let list: Vec<u32> = (0..rec.len() as u32)
            .filter(|&j| j as usize != i && (me.pos - rec[j as usize].pos).length_squared() < r2max)
            .collect();
        lengths_mod_8[list.len() % 8] += 1;
        let g = GradientTerms { rho_i: me.rho };
        let f = FluidForceTerms::<Antuono, _, 3> {
            u: me.vel,
            rho: me.rho,
            p: eos.pressure(me.rho),
            half_grad: me.half_grad,
            eos,
            visc,
            diffusion: PhantomData,
        };
        let g0 = lanes::sums(
            Isa::Scalar,
            rsph::simd::Separate,
            &k,
            &rec,
            &list,
            me.pos,
            &g,
        );
        let f0 = lanes::sums(
            Isa::Scalar,
            rsph::simd::Separate,
            &k,
            &rec,
            &list,
            me.pos,
            &f,
        );
        assert_eq!(g0.len(), 9, "6 entries of A_i and 3 of the gradient");
        assert_eq!(f0.len(), 5, "continuity, δ-term and 3 force components");
        assert!(
            f0[2] != 0.0 && f0[3] != 0.0 && f0[4] != 0.0,
            "the test must sum something"
        );
        for &isa in &vector {
            let g1 = lanes::sums(isa, rsph::simd::Separate, &k, &rec, &list, me.pos, &g);
            let f1 = lanes::sums(isa, rsph::simd::Separate, &k, &rec, &list, me.pos, &f);
            assert_eq!(
                g0.map(Real::to_bits),
                g1.map(Real::to_bits),
                "gradient {i} {isa:?}"
            );
            assert_eq!(
                f0.map(Real::to_bits),
                f1.map(Real::to_bits),
                "force {i} {isa:?}"
            );
        }
    }
    assert!(lengths_mod_8.iter().all(|&c| c > 0), "{lengths_mod_8:?}");
}

/// A still 3D tank (0.2 m cube of water, dx = 0.025 m, H/dx = 8) started at the hydrostatic
/// pressure: after 0.2 s (about 20 acoustic crossings of the depth) the pressure probed 0.05 m
/// above the floor, averaged over the last 0.1 s, is `ρ0 g (H − y)` within 3 %, and no
/// particle has passed a wall face.
///
/// The tolerance: measured +1.6 % here, at a coarse resolution with the probe 2 dx above the
/// floor (inside the wall particles' support, where the Adami extrapolation and the truncated
/// kernel sum carry O(dx/H) errors); 3 % leaves room for that and for the acoustic start-up
/// wave, while a pressure term of the wrong size in 3D (a 2D kernel normalisation, `V = dx²`
/// for walls or fluid) is off by tens of percent. The bar (1 m tank, dx = 0.04, 1 %
/// over the last second of 3 s) is the validation-tier test
/// `tests/validation/test_validate_still_tank_3d.py`.
#[test]
fn hydrostatic_3d_tank_holds_rho0_g_h_minus_y() {
    let (dx, depth, rho0, g) = (0.025, 0.2, 1000.0, 9.81);
    let (fluid, walls) = tank3(0.2, depth, 0.2, dx, 4, 0.3);
    let pressure: Vec<Real> = fluid.iter().map(|p| rho0 * g * (depth - p.y)).collect();
    let mut sim = Simulation::new(
        InitialState::<3> {
            fluid_positions: fluid,
            wall_positions: walls,
            fluid_pressure: pressure,
            ..Default::default()
        },
        Params {
            dx,
            c0: 20.0,
            rho0,
            threads: Some(2),
            ..Params::default()
        },
    )
    .unwrap();
    assert_eq!(sim.gravity(), Vec3::new(0.0, -9.81, 0.0));
    let y_probe = 0.05;
    let point = [Vec3::new(0.1, y_probe, 0.1)];
    let expected = rho0 * g * (depth - y_probe);
    let (mut sum, mut count) = (0.0, 0);
    while sim.time() < 0.2 {
        sim.step().unwrap();
        if sim.time() >= 0.1 {
            sum += sim.probe(&point)[0].1;
            count += 1;
        }
    }
    let mean = sum / count as Real;
    let err = (mean - expected) / expected;
    eprintln!("3D still tank: p({y_probe}) = {mean:.2} Pa, rho0 g (H - y) = {expected:.2} Pa, error {:.3} %", 100.0 * err);
    assert!(err.abs() < 0.03, "mean {mean} Pa vs {expected} Pa");
    for p in sim.positions() {
        assert!(
            p.x > 0.0 && p.x < 0.2 && p.z > 0.0 && p.z < 0.2 && p.y > 0.0,
            "particle at {p:?} passed a wall face"
        );
    }
}

#[test]
fn parameters_follow_the_dimension_or_are_refused_by_name() {
    let (fluid, walls) = tank3(0.1, 0.1, 0.1, 0.025, 4, 0.15);
    let make = |p: Params| {
        Simulation::<3>::new(
            InitialState {
                fluid_positions: fluid.clone(),
                wall_positions: walls.clone(),
                ..Default::default()
            },
            Params {
                dx: 0.025,
                c0: 20.0,
                threads: Some(1),
                ..p
            },
        )
        .map(|s| s.gravity())
    };
    // The default follows the dimension: (0, −9.81) is (0, −9.81, 0) in 3D.
    assert_eq!(make(Params::default()).unwrap(), Vec3::new(0.0, -9.81, 0.0));
    let g3 = Params {
        gravity: Gravity::from([0.0, 0.0, -2.0]),
        ..Params::default()
    };
    assert_eq!(make(g3).unwrap(), Vec3::new(0.0, 0.0, -2.0));
    let refusals = [
        (
            Params {
                gravity: Gravity::from([0.0, -1.0]),
                ..Params::default()
            },
            "gravity: got [0.0, -1.0] (2 numbers), but the particles are 3D",
        ),
        (
            Params {
                domain: Some(Domain::from([0.0, 0.0, 1.0, 1.0])),
                ..Params::default()
            },
            "domain: got [0.0, 0.0, 1.0, 1.0] (4 numbers), but the particles are 3D",
        ),
        (
            Params {
                damping: vec![Zone::from([0.0, 0.0, 1.0, 0.0, 0.1, 10.0])],
                ..Params::default()
            },
            "damping[0]: has 6 numbers (a 2D zone), but the particles are 3D",
        ),
    ];
    for (p, want) in refusals {
        let got = make(p).unwrap_err().to_string();
        assert!(
            got.starts_with(want),
            "{got:?} does not start with {want:?}"
        );
    }
    // and the other way round: 3D parameters in a 2D run
    let (f2, w2) = (
        vec![
            rsph::Vec2::new(0.0125, 0.0125),
            rsph::Vec2::new(0.0375, 0.0125),
        ],
        Vec::new(),
    );
    let p2 = Params {
        dx: 0.025,
        periodic_z: true,
        ..Params::default()
    };
    let e = Simulation::<2>::new(
        InitialState {
            fluid_positions: f2,
            wall_positions: w2,
            ..Default::default()
        },
        p2,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(
        e.starts_with("periodic_z: got True, but the particles are 2D"),
        "{e}"
    );
}

#[test]
fn a_3d_damping_zone_damps_along_its_plane_normal() {
    // A zone on the plane z = 0 (normal +z): a particle inside it gets −β ((D − s)/D)² u, one
    // outside none. Two particles at rest except for their velocity, no gravity, far apart.
    let dx = 0.02;
    let fluid = vec![Vec3::new(0.5, 0.5, 0.01), Vec3::new(0.1, 0.5, 0.5)];
    let u = Vec3::new(0.3, -0.2, 0.1);
    let sim = Simulation::<3>::new(
        InitialState {
            fluid_positions: fluid,
            fluid_velocities: vec![u, u],
            // masses given (a restart): the spacing check of fresh lattices does not apply
            fluid_masses: vec![1000.0 * dx * dx * dx; 2],
            ..Default::default()
        },
        Params {
            dx,
            c0: 20.0,
            gravity: Gravity::from([0.0, 0.0, 0.0]),
            damping: vec![Zone::from([0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.1, 50.0])],
            threads: Some(1),
            ..Params::default()
        },
    )
    .unwrap();
    let a = sim.accelerations();
    let f = (0.1 - 0.01) / 0.1;
    let want = u * (-50.0 * f * f);
    assert!((a[0] - want).length() < 1e-12, "{:?} vs {want:?}", a[0]);
    assert_eq!(a[1], Vec3::ZERO);
}
