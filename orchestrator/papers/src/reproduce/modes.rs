//! The bending modes of a MuJoCo plant, from MuJoCo's own forces: the model is linearised at its
//! initial state (q̇ = 0, inputs 0) by central differences of the joint forces MuJoCo computes
//! (passive springs and dampers minus the bias force, i.e. gravity and Coriolis terms), and the
//! modes are the eigenvalues of the first-order system [[0, I], [−M⁻¹K, −M⁻¹D]]. What the
//! causes of paper 003 quote as "mode 2" is measured here, not copied from make_beam.py.

use nalgebra::DMatrix;

/// One mode: its undamped natural frequency and its damping ratio.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// |λ| / 2π [Hz].
    pub hz: f64,
    /// −Re λ / |λ|.
    pub zeta: f64,
}

/// The step of the central differences: small against the hinge angles of a bending beam
/// (1e-4 rad at most), large against rounding (the forces are ~1e-3 N·m per 1e-6 rad).
const DELTA: f64 = 1e-6;

/// The modes of `plant` (every joint a scalar hinge or slide), lowest first: one per complex
/// pair of eigenvalues (overdamped modes, with real eigenvalues, are left out).
pub fn modes(plant: &mut mujoco_plant::Plant) -> Result<Vec<Mode>, mujoco_plant::PlantError> {
    let joints: Vec<String> = plant.scalar_joints().into_iter().map(|j| j.name).collect();
    let n = joints.len();
    let mass = DMatrix::from_row_slice(n, n, &plant.mass_matrix()[..n * n]);
    let mut stiffness = DMatrix::zeros(n, n);
    let mut damping = DMatrix::zeros(n, n);
    for (j, name) in joints.iter().enumerate() {
        let q = plant.joint_position(name)?;
        let dq = |plant: &mut mujoco_plant::Plant, dx: f64| {
            plant
                .set_joint_position(name, q + dx)
                .map(|()| force(plant))
        };
        let (plus, minus) = (dq(plant, DELTA)?, dq(plant, -DELTA)?);
        plant.set_joint_position(name, q)?;
        let dv = |plant: &mut mujoco_plant::Plant, dx: f64| {
            plant.set_joint_velocity(name, dx).map(|()| force(plant))
        };
        let (vplus, vminus) = (dv(plant, DELTA)?, dv(plant, -DELTA)?);
        plant.set_joint_velocity(name, 0.0)?;
        for i in 0..n {
            stiffness[(i, j)] = -(plus[i] - minus[i]) / (2.0 * DELTA);
            damping[(i, j)] = -(vplus[i] - vminus[i]) / (2.0 * DELTA);
        }
    }
    Ok(eigen_modes(&mass, &stiffness, &damping))
}

/// The joint forces MuJoCo applies at the current state, inputs aside: passive minus bias.
fn force(plant: &mujoco_plant::Plant) -> Vec<f64> {
    let data = plant.data();
    data.qfrc_passive()
        .iter()
        .zip(data.qfrc_bias())
        .map(|(p, b)| p - b)
        .collect()
}

/// The modes of M ẍ + D ẋ + K x = 0, lowest first (NaN matrices give no modes).
fn eigen_modes(mass: &DMatrix<f64>, stiffness: &DMatrix<f64>, damping: &DMatrix<f64>) -> Vec<Mode> {
    let n = mass.nrows();
    let Some(inv) = mass.clone().try_inverse() else {
        return Vec::new();
    };
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&(-&inv * stiffness));
    a.view_mut((n, n), (n, n)).copy_from(&(-&inv * damping));
    let mut modes: Vec<Mode> = a
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im > 0.0)
        .map(|l| Mode {
            hz: l.norm() / (2.0 * std::f64::consts::PI),
            zeta: -l.re / l.norm(),
        })
        .collect();
    modes.sort_by(|a, b| a.hz.total_cmp(&b.hz));
    modes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_masses_on_springs_have_their_textbook_modes() {
        // m = 1, springs k = 1 to the wall and between them: ω² = 1 and 3 (undamped); a damping
        // D = c K gives ζ = c ω / 2.
        let m = DMatrix::identity(2, 2);
        let k = DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 2.0]);
        let c = 0.01;
        let modes = eigen_modes(&m, &k, &(&k * c));
        assert_eq!(modes.len(), 2);
        for (mode, w2) in modes.iter().zip([1.0_f64, 3.0]) {
            let w = w2.sqrt();
            assert!(
                (mode.hz * 2.0 * std::f64::consts::PI - w).abs() < 1e-9,
                "{mode:?}"
            );
            assert!((mode.zeta - c * w / 2.0).abs() < 1e-9, "{mode:?}");
        }
    }
}
