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
    assert_eq!(bits(a.positions()), bits(b.positions()));
    assert_eq!(bits(a.velocities()), bits(b.velocities()));
    let rb = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(rb(a.densities()), rb(b.densities()));
    assert_eq!(rb(a.wall_pressure()), rb(b.wall_pressure()));
    // The drop has moved: the comparison is not between two untouched states.
    assert!(a.velocities().iter().any(|v| v.length() > 1.0));
}
