//! Pair terms conserve linear momentum and the δ-term conserves mass, on random particle sets
//! (jittered lattice, random densities and velocities, no walls, no gravity, no damping).
use rand::{rngs::SmallRng, Rng, SeedableRng};
use rsph::boundary::adami::WallSlip;
use rsph::forces::{evaluate, Model, StageTimes, StateRef, Workspace};
use rsph::kernel::WendlandC2;
use rsph::physics::equation_of_state::LinearEos;
use rsph::{Real, Vec2};

struct Cloud {
    pos: Vec<Vec2>,
    vel: Vec<Vec2>,
    rho: Vec<Real>,
    mass: Vec<Real>,
}

fn cloud(seed: u64, random_velocity: bool, random_density: bool) -> Cloud {
    let dx = 0.01;
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut pos = Vec::new();
    for i in 0..30 {
        for j in 0..25 {
            let jitter =
                Vec2::new(rng.random::<Real>() - 0.5, rng.random::<Real>() - 0.5) * (0.6 * dx);
            pos.push(Vec2::new(i as Real * dx, j as Real * dx) + jitter);
        }
    }
    let n = pos.len();
    let vel = (0..n)
        .map(|_| {
            if random_velocity {
                Vec2::new(rng.random::<Real>() - 0.5, rng.random::<Real>() - 0.5) * 2.0
            } else {
                Vec2::ZERO
            }
        })
        .collect();
    let rho: Vec<Real> = (0..n)
        .map(|_| {
            if random_density {
                1000.0 + 20.0 * (rng.random::<Real>() - 0.5)
            } else {
                1000.0
            }
        })
        .collect();
    let mass = rho
        .iter()
        .map(|r| r * dx * dx * (0.9 + 0.2 * rng.random::<Real>()))
        .collect();
    Cloud {
        pos,
        vel,
        rho,
        mass,
    }
}

fn model(delta: Real, alpha: Real) -> Model {
    Model {
        kernel: WendlandC2::new(0.02),
        eos: LinearEos {
            c0: 30.0,
            rho0: 1000.0,
        },
        dx: 0.01,
        gravity: Vec2::ZERO,
        delta,
        alpha,
        wall_slip: WallSlip::FreeSlip,
        clamp_wall_pressure: true,
        damping: Vec::new(),
        skin: 0.0,
    }
}

fn rhs(m: &Model, c: &Cloud) -> (Vec<Real>, Vec<Vec2>) {
    let n = c.pos.len();
    let mut ws = Workspace::new(n, &[], [-0.05, -0.05, 0.35, 0.3], m.kernel.h());
    let mut drho = vec![0.0; n];
    let mut acc = vec![Vec2::ZERO; n];
    let s = StateRef {
        pos: &c.pos,
        vel: &c.vel,
        rho: &c.rho,
        mass: &c.mass,
    };
    evaluate(
        m,
        s,
        &mut ws,
        &mut drho,
        &mut acc,
        &mut StageTimes::default(),
    );
    (drho, acc)
}

/// |Σ m_i a_i| relative to Σ |m_i a_i|: the pair forces cancel exactly in exact arithmetic, so
/// what remains is round-off, ≈ 1e-16 × √(pairs); 1e-12 leaves room and still catches any
/// non-antisymmetric pair term (which shows up at O(1)).
fn momentum_residual(c: &Cloud, acc: &[Vec2]) -> Real {
    let mut total = Vec2::ZERO;
    let mut scale = 0.0;
    for i in 0..acc.len() {
        total += acc[i] * c.mass[i];
        scale += (acc[i] * c.mass[i]).length();
    }
    assert!(scale > 0.0);
    total.length() / scale
}

#[test]
fn pressure_term_conserves_linear_momentum() {
    let c = cloud(1, false, true);
    let (_, acc) = rhs(&model(0.1, 0.0), &c);
    let r = momentum_residual(&c, &acc);
    assert!(r < 1e-12, "residual {r}");
}

#[test]
fn viscous_term_conserves_linear_momentum() {
    let c = cloud(2, true, false);
    let (_, acc) = rhs(&model(0.0, 0.5), &c);
    let r = momentum_residual(&c, &acc);
    assert!(r < 1e-12, "residual {r}");
}

#[test]
fn pressure_and_viscous_terms_together_conserve_momentum() {
    let c = cloud(3, true, true);
    let (_, acc) = rhs(&model(0.1, 0.02), &c);
    let r = momentum_residual(&c, &acc);
    assert!(r < 1e-12, "residual {r}");
}

#[test]
fn delta_term_conserves_mass() {
    // Zero velocity: Dρ/Dt is the δ-term alone, and Σ V_i dρ_i/dt = 0 by antisymmetry of ψ_ij.
    let c = cloud(4, false, true);
    let (drho, _) = rhs(&model(0.1, 0.0), &c);
    let mut total = 0.0;
    let mut scale = 0.0;
    for i in 0..drho.len() {
        let v = c.mass[i] / c.rho[i];
        total += v * drho[i];
        scale += (v * drho[i]).abs();
    }
    assert!(scale > 0.0);
    assert!(
        total.abs() < 1e-12 * scale,
        "Σ V dρ/dt = {total}, scale {scale}"
    );
}
