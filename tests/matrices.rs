//! Contract §7.3 and §5: the global matrices at random states — `M`
//! symmetric positive definite and equal to the Hessian of the kinetic
//! energy, `G` skew-symmetric and linear in the wheel speeds, `B_1` the
//! gimbal-rate part of the velocity terms, and the equation of motion
//! assembled from them reproducing the accelerations.

mod common;
use common::*;
use gyroflex::dynamics::{accelerations, global_matrices, kinematics, Workspace};
use gyroflex::model::Model;
use gyroflex::system::{quantities_at, Inputs, StateLayout};
use nalgebra::DMatrix;

fn kinetic_energy(model: &Model, ws: &mut Workspace, x: &[f64]) -> f64 {
    kinematics::update(model, ws, x);
    quantities_at(ws, model, x).kinetic
}

/// Speeds `z = [u | γ̇ | Ω]` written into a state vector.
fn with_speeds(l: &StateLayout, x: &[f64], z: &[f64]) -> Vec<f64> {
    let mut y = x.to_vec();
    y[l.u()].copy_from_slice(&z[..l.nu]);
    y[l.gamma_dot()].copy_from_slice(&z[l.nu..l.nu + l.nd]);
    y[l.omega()].copy_from_slice(&z[l.nu + l.nd..]);
    y
}

/// The augmented mass matrix equals the Hessian of the kinetic energy that
/// `system_quantities` sums body by body: `M_ij = T(e_i + e_j) − T(e_i) −
/// T(e_j)` holds exactly for a quadratic form, so the only error is
/// round-off, ~1e-15 of the largest entry per operation; 1e-12 allows for
/// the sums.
#[test]
fn mass_matrix_is_the_hessian_of_kinetic_energy() {
    for path in example_models() {
        hessian_check(&build(&spec(&path)));
    }
}

fn hessian_check(model: &Model) {
    let model = model.clone();
    let mut ws = Workspace::new(&model);
    let l = ws.layout;
    let mut rng = Rng::new(7);
    for _ in 0..5 {
        let mut x = random_state(&model, &mut rng, 1.0);
        // Modal coordinates within the consistent stiffening's validity
        // (slopes ≲ 0.05 rad; its second-order mass matrix is definite only
        // for small slopes, docs/derivation.md (10.13)).
        for b in &model.bodies {
            if let Some(f) = &b.flex {
                x[f.q_offset..f.q_offset + f.n_modes]
                    .iter_mut()
                    .for_each(|v| *v *= 0.05);
            }
        }
        accelerations(&model, &mut ws, &x, &Inputs::new(&model)).unwrap();
        let mz = ws.mz.clone();
        let nz = l.nz();
        let scale = mz.amax();
        let mut e = vec![0.0; nz];
        let mut t_unit = vec![0.0; nz];
        for i in 0..nz {
            e[i] = 1.0;
            t_unit[i] = kinetic_energy(&model, &mut ws, &with_speeds(&l, &x, &e));
            e[i] = 0.0;
        }
        for i in 0..nz {
            assert!((2.0 * t_unit[i] - mz[(i, i)]).abs() < 1e-12 * scale);
            for j in 0..i {
                e[i] = 1.0;
                e[j] = 1.0;
                let t = kinetic_energy(&model, &mut ws, &with_speeds(&l, &x, &e));
                e[i] = 0.0;
                e[j] = 0.0;
                let mij = t - t_unit[i] - t_unit[j];
                assert!(
                    (mij - mz[(i, j)]).abs() < 1e-12 * scale,
                    "{}: M[{i},{j}] = {} but the Hessian of T gives {mij}",
                    model.name,
                    mz[(i, j)]
                );
            }
        }
    }
}

/// `M` symmetric positive definite, `G` skew-symmetric, at 100 random
/// states. Symmetry and skew-symmetry are structural (exact up to
/// round-off in the assembled sums: 1e-13 relative); positive definiteness
/// by the smallest eigenvalue.
#[test]
fn mass_matrix_spd_and_gyroscopic_matrix_skew_at_random_states() {
    for name in ["tree8_all_hinges", "space_structure"] {
        spd_and_skew(&build(&spec_named(name)));
    }
}

fn spd_and_skew(model: &Model) {
    let model = model.clone();
    let mut ws = Workspace::new(&model);
    let mut rng = Rng::new(11);
    for _ in 0..100 {
        let mut x = random_state(&model, &mut rng, 500.0);
        // Modal coordinates within the small-deformation range.
        for b in &model.bodies {
            if let Some(f) = &b.flex {
                x[f.q_offset..f.q_offset + f.n_modes]
                    .iter_mut()
                    .for_each(|v| *v *= 0.05);
            }
        }
        let gm = global_matrices(&model, &mut ws, &x, &Inputs::new(&model)).unwrap();
        let m = &gm.m;
        let asym = (m - m.transpose()).amax();
        assert!(asym <= 1e-13 * m.amax(), "M not symmetric: {asym}");
        let eig = nalgebra::SymmetricEigen::new(m.clone()).eigenvalues;
        assert!(eig.min() > 0.0, "M not positive definite: {}", eig.min());
        let g = &gm.g;
        assert!(g.amax() > 0.0, "G vanished with spinning wheels");
        let sym = (g + g.transpose()).amax();
        assert!(sym <= 1e-13 * g.amax(), "G not skew: {sym}");
    }
}

/// `G` is the part of the velocity terms bilinear in hinge speeds and wheel
/// speeds, `B_1 γ̇` the part bilinear in gimbal rates and wheel speeds; both
/// checked by polarisation of the assembled generalized-force vector (its
/// velocity part is a quadratic form in z, so the identity is exact up to
/// round-off, 1e-12 relative), which is computed without the matrices.
#[test]
fn gyroscopic_and_gimbal_rate_maps_match_the_velocity_terms() {
    let mut s = spec_named("tree8_all_hinges");
    s.gravity = [0.0; 3];
    for b in &mut s.bodies {
        b.joint.stiffness = None;
        b.joint.damping = None;
    }
    let model = build(&s);
    let mut ws = Workspace::new(&model);
    let l = ws.layout;
    let inputs = Inputs::new(&model);
    let mut rng = Rng::new(3);
    for _ in 0..20 {
        let x = random_state(&model, &mut rng, 300.0);
        let gm = global_matrices(&model, &mut ws, &x, &inputs).unwrap();
        // f(u, γ̇, Ω): u rows of the assembled forces with one group of speeds.
        let mut f = |u: bool, gd: bool, om: bool| -> Vec<f64> {
            let mut y = x.clone();
            if !u {
                y[l.u()].iter_mut().for_each(|v| *v = 0.0);
            }
            if !gd {
                y[l.gamma_dot()].iter_mut().for_each(|v| *v = 0.0);
            }
            if !om {
                y[l.omega()].iter_mut().for_each(|v| *v = 0.0);
            }
            accelerations(&model, &mut ws, &y, &inputs).unwrap();
            ws.qz[..l.nu].to_vec()
        };
        let (fuo, fu, fo, f0) = (
            f(true, false, true),
            f(true, false, false),
            f(false, false, true),
            f(false, false, false),
        );
        let (fgo, fg) = (f(false, true, true), f(false, true, false));
        let u = nalgebra::DVector::from_column_slice(&x[l.u()]);
        let gd = nalgebra::DVector::from_column_slice(&x[l.gamma_dot()]);
        let gu = &gm.g * &u;
        let b1g = &gm.b1 * &gd;
        let scale = gu.amax().max(b1g.amax());
        for k in 0..l.nu {
            let bilinear_u = fuo[k] - fu[k] - fo[k] + f0[k];
            assert!((bilinear_u + gu[k]).abs() < 1e-12 * scale, "G row {k}");
            let bilinear_g = fgo[k] - fg[k] - fo[k] + f0[k];
            assert!((bilinear_g - b1g[k]).abs() < 1e-12 * scale, "B1 row {k}");
        }
        // G is linear in Ω: doubling every wheel speed doubles it.
        let mut y = x.clone();
        y[l.omega()].iter_mut().for_each(|v| *v *= 2.0);
        let g2 = global_matrices(&model, &mut ws, &y, &inputs).unwrap().g;
        assert!((&g2 - &gm.g * 2.0).amax() < 1e-12 * g2.amax());
    }
}

/// The equation of motion in global-matrix form (contract §5) holds with
/// the computed accelerations, and `B_2`, `B_3` are the negated coupling
/// blocks of the mass matrix: tested with random gimbal and wheel
/// accelerations imposed in prescribed mode. Residual relative to the
/// largest term, 1e-11 (a solve of a ~30×30 system with condition ~1e3).
#[test]
fn global_equation_of_motion_holds() {
    use gyroflex::model::schema::DriveMode;
    let mut s = spec_named("tree8_all_hinges");
    for d in &mut s.vscmgs {
        d.drive = DriveMode::Prescribed;
        d.kind = gyroflex::model::DeviceKind::Vscmg;
    }
    let model = build(&s);
    let mut ws = Workspace::new(&model);
    let l = ws.layout;
    let mut rng = Rng::new(5);
    for _ in 0..20 {
        let x = random_state(&model, &mut rng, 300.0);
        let mut inputs = Inputs::new(&model);
        for i in 0..l.nd {
            inputs.omega_dot_cmd[i] = 10.0 * rng.uniform();
            inputs.tau[i % l.nu] += rng.uniform();
        }
        inputs.f_ext[0] = nalgebra::Vector3::new(1.0, -2.0, 0.5);
        inputs.t_ext[3] = nalgebra::Vector3::new(0.3, 0.1, -0.2);
        let gm = global_matrices(&model, &mut ws, &x, &inputs).unwrap();
        let u = nalgebra::DVector::from_column_slice(&x[l.u()]);
        let gd = nalgebra::DVector::from_column_slice(&x[l.gamma_dot()]);
        let lhs = &gm.m * &gm.u_dot + (&gm.g + &gm.d) * &u + &gm.k * &gm.deflection;
        let rhs =
            &gm.q_nl + &gm.q_ext + &gm.b1 * &gd + &gm.b2 * &gm.gamma_ddot + &gm.b3 * &gm.omega_dot;
        let scale = lhs.amax().max((&gm.m * &gm.u_dot).amax());
        assert!(
            (&lhs - &rhs).amax() < 1e-11 * scale,
            "residual {}",
            (&lhs - &rhs).amax()
        );
        for i in 0..l.nd {
            assert_eq!(gm.omega_dot[i], inputs.omega_dot_cmd[i]);
            assert_eq!(gm.gamma_ddot[i], 0.0);
        }
        // B_2 and B_3 from the mass matrix's coupling blocks.
        let mz: &DMatrix<f64> = &ws.mz;
        for a in 0..l.nu {
            for i in 0..l.nd {
                assert_eq!(gm.b2[(a, i)], -mz[(a, l.nu + i)]);
                assert_eq!(gm.b3[(a, i)], -mz[(a, l.nu + l.nd + i)]);
            }
        }
    }
}
