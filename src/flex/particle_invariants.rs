//! The modal invariants of a particle-based (beam or nodal) body: the sums
//! of docs/derivation.md eq. (11.1)–(11.2) over its particles. Kept apart
//! from [`super::invariants`] (which knows no bodies) so that the body and
//! its invariants do not import each other.

use super::body::FlexBody;
use super::invariants::ModalInvariants;
use nalgebra::{DMatrix, Matrix3, Vector3};

impl ModalInvariants {
    /// The invariants of a particle-based (beam or nodal) body, without
    /// foreshortening: the sums of eq. (11.1)–(11.2) over its particles,
    /// rotary inertia included.
    pub fn from_particles(body: &FlexBody) -> ModalInvariants {
        if let Some(inv) = &body.invariants {
            return inv.clone();
        }
        let nm = body.n_modes;
        let mut mass = 0.0;
        let mut first = Vector3::zeros();
        let mut inertia = Matrix3::zeros();
        let mut rot = Matrix3::zeros();
        let mut shape = vec![Vector3::zeros(); nm];
        let mut ps = vec![Matrix3::zeros(); nm];
        let mut ss = vec![Matrix3::zeros(); nm * nm];
        let mut rs = vec![Vector3::zeros(); nm];
        let mut rss = DMatrix::zeros(nm, nm);
        for p in &body.particles {
            let (r, pm) = (p.r_PB_B, p.mass);
            mass += pm;
            first += r * pm;
            inertia += (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * pm + p.I_B;
            rot += p.I_B;
            for a in 0..nm {
                shape[a] += p.phi[a] * pm;
                ps[a] += r * p.phi[a].transpose() * pm;
                rs[a] += p.I_B * p.psi[a];
                for b in 0..nm {
                    ss[a * nm + b] += p.phi[a] * p.phi[b].transpose() * pm;
                }
                // Symmetric by construction (the loader symmetrises).
                for b in 0..=a {
                    rss[(a, b)] += p.psi[a].dot(&(p.I_B * p.psi[b]));
                }
            }
        }
        for a in 0..nm {
            for b in 0..a {
                rss[(b, a)] = rss[(a, b)];
            }
        }
        ModalInvariants::new(mass, first, inertia, rot, shape, ps, ss, rs, rss)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flex::body::Particle;

    /// A few particles with rotary inertia and shapes from a fixed
    /// pseudo-random sequence (no symmetry to hide a wrong index).
    fn body() -> FlexBody {
        let mut r = 0.37f64;
        let mut next = || {
            r = (r * 9301.0 + 0.4927).fract();
            2.0 * r - 1.0
        };
        let nm = 3;
        let mut v3 = || Vector3::new(next(), next(), next());
        let particles = (0..5)
            .map(|k| {
                let a = Matrix3::from_columns(&[v3(), v3(), v3()]);
                Particle {
                    r_PB_B: v3() * 2.0,
                    mass: 1.0 + k as f64,
                    I_B: a * a.transpose() * 0.1,
                    phi: (0..nm).map(|_| v3()).collect(),
                    psi: (0..nm).map(|_| v3()).collect(),
                    fs: None,
                }
            })
            .collect();
        FlexBody::new(
            nm,
            particles,
            Vec::new(),
            DMatrix::zeros(nm, nm),
            vec![0.0; nm],
            None,
        )
    }

    /// The deformed sums from the invariants (eq. (11.3)–(11.7)) equal the
    /// direct sums over the particles at `ρ = p + Φη`, to round-off (1e-13
    /// relative: a few dozen terms of order one).
    #[test]
    fn invariant_sums_equal_the_particle_sums() {
        let mut b = body();
        b.finish();
        let inv = ModalInvariants::from_particles(&b);
        let eta = [0.3, -0.7, 0.45];
        let eta_d = [-1.1, 0.25, 0.8];
        let d = inv.deformed(&eta, &eta_d);
        let (mut s, mut sd, mut j) = (Vector3::zeros(), Vector3::zeros(), Matrix3::zeros());
        let (mut n, mut h) = (Matrix3::zeros(), Vector3::zeros());
        let mut bm = [Vector3::zeros(); 3];
        let mut rm = [Matrix3::zeros(); 3];
        for p in &b.particles {
            let mut rho = p.r_PB_B;
            let mut rd = Vector3::zeros();
            let mut om = Vector3::zeros();
            for m in 0..3 {
                rho += p.phi[m] * eta[m];
                rd += p.phi[m] * eta_d[m];
                om += p.psi[m] * eta_d[m];
            }
            s += rho * p.mass;
            sd += rd * p.mass;
            j +=
                (Matrix3::identity() * rho.norm_squared() - rho * rho.transpose()) * p.mass + p.I_B;
            n += rho * rd.transpose() * p.mass;
            h += rho.cross(&rd) * p.mass + p.I_B * om;
            for m in 0..3 {
                bm[m] += rho.cross(&p.phi[m]) * p.mass + p.I_B * p.psi[m];
                rm[m] += p.phi[m] * rho.transpose() * p.mass;
            }
        }
        let close = |a: f64, b: f64| assert!(a <= 1e-13 * b.max(1.0), "{a:e} vs {b:e}");
        close((d.s - s).amax(), s.amax());
        close((d.s_dot - sd).amax(), sd.amax());
        close((d.j - j).amax(), j.amax());
        close((d.n - n).amax(), n.amax());
        close((d.h_el - h).amax(), h.amax());
        for m in 0..3 {
            close((inv.moment(&eta, m) - bm[m]).amax(), bm[m].amax());
            close((inv.shape_position(&eta, m) - rm[m]).amax(), rm[m].amax());
        }
        // Modal mass (11.5) equals the particles' (FlexBody::finish).
        close(
            (inv.modal_mass() - &b.modal_mass).amax(),
            b.modal_mass.amax(),
        );
    }

    /// A point mass added to the invariants equals a particle added to the
    /// body (both at a node, with its shapes).
    #[test]
    fn point_mass_adds_like_a_particle() {
        let mut b = body();
        let (p, phi) = (Vector3::new(0.5, -1.0, 2.0), b.particles[0].phi.clone());
        let mut inv = ModalInvariants::from_particles(&b);
        inv.add_point_mass(&p, &phi, 3.5);
        b.particles.push(Particle {
            r_PB_B: p,
            mass: 3.5,
            I_B: Matrix3::zeros(),
            phi,
            psi: vec![Vector3::zeros(); 3],
            fs: None,
        });
        let direct = ModalInvariants::from_particles(&b);
        assert!((inv.inertia - direct.inertia).amax() < 1e-13 * direct.inertia.amax());
        for k in 0..9 {
            assert!((inv.shape_shape[k] - direct.shape_shape[k]).amax() < 1e-13);
            assert!((inv.cross[k] - direct.cross[k]).amax() < 1e-13);
        }
        for m in 0..3 {
            assert!((inv.moment0[m] - direct.moment0[m]).amax() < 1e-13);
            assert!((inv.inertia1[m] - direct.inertia1[m]).amax() < 1e-13);
        }
        assert_eq!(inv.mass, direct.mass);
    }
}
