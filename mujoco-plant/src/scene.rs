//! What a viewer needs to draw a plant: its bodies and the primitive shapes of their geoms
//! ([`Scene`], once), and at every point the bodies' poses ([`Plant::write_pose`]).
//!
//! Poses are in the world frame, as MuJoCo's `xpos`/`xquat` after the step's kinematics: a
//! viewer that draws each body in its own frame and each geom at its offset in that frame shows
//! the model as MuJoCo sees it. Meshes, height fields and SDFs become their bounding box.

use mujoco_rs::prelude::MjtGeomBase as Geom;
use mujoco_rs::prelude::MjtObjBase as mjtObj;

use crate::plant::Plant;

/// The shape of a geom, in its own frame (MuJoCo's sizes: half-lengths and radii).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A box of these half-extents.
    Box {
        half: [f64; 3],
    },
    Sphere {
        radius: f64,
    },
    /// Along the geom's z axis.
    Capsule {
        radius: f64,
        half_length: f64,
    },
    /// Along the geom's z axis.
    Cylinder {
        radius: f64,
        half_length: f64,
    },
    Ellipsoid {
        radii: [f64; 3],
    },
    /// In the geom's xy plane; half-extents, 0 for an infinite plane.
    Plane {
        half: [f64; 2],
    },
    /// A mesh, height field or SDF, as its axis-aligned bounding box in the geom frame.
    Bounds {
        center: [f64; 3],
        half: [f64; 3],
    },
}

/// One geom of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneGeom {
    /// Its name, or `geom<i>` when it has none.
    pub name: String,
    /// The body it belongs to (an index into [`Scene::bodies`]).
    pub body: usize,
    pub shape: Shape,
    /// Offset in the body frame.
    pub pos: [f64; 3],
    /// Orientation in the body frame, MuJoCo's order (w, x, y, z).
    pub quat: [f64; 4],
    /// Colour (its material's, else its own).
    pub rgba: [f32; 4],
}

/// The bodies and geoms of a plant's model.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Body names in model order; `world` first; unnamed bodies `body<i>`.
    pub bodies: Vec<String>,
    /// Visible geoms (those of rendering group 0 to 2, as MuJoCo's viewer shows by default).
    pub geoms: Vec<SceneGeom>,
}

/// Numbers per body in [`Plant::write_pose`]: position (3) and orientation (4, w x y z).
pub const POSE_LEN: usize = 7;

impl Plant {
    /// The model's bodies and geoms.
    pub fn scene(&self) -> Scene {
        let model = self.model();
        let nbody = model.ffi().nbody.max(0) as usize;
        let bodies = (0..nbody)
            .map(|i| match model.id_to_name(mjtObj::mjOBJ_BODY, i) {
                Some(n) if !n.is_empty() => n.to_string(),
                _ => format!("body{i}"),
            })
            .collect();
        let ngeom = model.ffi().ngeom.max(0) as usize;
        let mut geoms = Vec::new();
        for g in 0..ngeom {
            if model.geom_group()[g] > 2 {
                continue;
            }
            let size = model.geom_size()[g];
            let shape = match model.geom_type()[g] {
                Geom::mjGEOM_BOX => Shape::Box { half: size },
                Geom::mjGEOM_SPHERE => Shape::Sphere { radius: size[0] },
                Geom::mjGEOM_CAPSULE => Shape::Capsule {
                    radius: size[0],
                    half_length: size[1],
                },
                Geom::mjGEOM_CYLINDER => Shape::Cylinder {
                    radius: size[0],
                    half_length: size[1],
                },
                Geom::mjGEOM_ELLIPSOID => Shape::Ellipsoid { radii: size },
                Geom::mjGEOM_PLANE => Shape::Plane {
                    half: [size[0], size[1]],
                },
                _ => {
                    let aabb = model.geom_aabb()[g];
                    Shape::Bounds {
                        center: [aabb[0], aabb[1], aabb[2]],
                        half: [aabb[3], aabb[4], aabb[5]],
                    }
                }
            };
            let matid = model.geom_matid()[g];
            let rgba = usize::try_from(matid)
                .ok()
                .and_then(|m| model.mat_rgba().get(m).copied())
                .unwrap_or(model.geom_rgba()[g]);
            geoms.push(SceneGeom {
                name: match model.id_to_name(mjtObj::mjOBJ_GEOM, g) {
                    Some(n) if !n.is_empty() => n.to_string(),
                    _ => format!("geom{g}"),
                },
                body: usize::try_from(model.geom_bodyid()[g]).unwrap_or(0),
                shape,
                pos: model.geom_pos()[g],
                quat: model.geom_quat()[g],
                rgba,
            });
        }
        Scene { bodies, geoms }
    }

    /// The number of joint positions (`nq`).
    pub fn qpos_len(&self) -> usize {
        self.model().ffi().nq.max(0) as usize
    }

    /// Writes the current joint positions into `qpos` (`nq` numbers) and every body's world
    /// pose into `poses` ([`POSE_LEN`] numbers per body: x y z, then w x y z). After a step the
    /// kinematics are those of the state at the end of the step, consistent with `qpos`.
    pub fn write_pose(&self, qpos: &mut [f64], poses: &mut [f64]) {
        let data = self.data();
        for (q, v) in qpos.iter_mut().zip(data.qpos()) {
            *q = *v;
        }
        for ((out, p), q) in poses
            .chunks_exact_mut(POSE_LEN)
            .zip(data.xpos())
            .zip(data.xquat())
        {
            out[..3].copy_from_slice(p);
            out[3..].copy_from_slice(q);
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn crane() -> Plant {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../models/crane3d.xml");
        Plant::builder(path).comm_step(0.01).build().unwrap()
    }

    #[test]
    fn the_crane_scene_lists_its_bodies_and_primitive_geoms() {
        let scene = crane().scene();
        assert_eq!(scene.bodies[0], "world");
        assert!(
            scene.bodies.iter().any(|b| b == "payload"),
            "{:?}",
            scene.bodies
        );
        assert!(
            scene
                .geoms
                .iter()
                .any(|g| matches!(g.shape, Shape::Plane { .. }))
        );
        assert!(
            scene
                .geoms
                .iter()
                .any(|g| matches!(g.shape, Shape::Capsule { .. }))
        );
        assert!(scene.geoms.iter().all(|g| g.body < scene.bodies.len()));
    }

    #[test]
    fn poses_follow_the_state_at_the_end_of_the_step() {
        let mut plant = crane();
        let ux = plant.input_index("ux").unwrap();
        plant.set_input(ux, 1.0);
        for _ in 0..20 {
            plant.step().unwrap();
        }
        let nbody = plant.scene().bodies.len();
        let mut qpos = vec![0.0; plant.qpos_len()];
        let mut poses = vec![0.0; nbody * POSE_LEN];
        plant.write_pose(&mut qpos, &mut poses);
        assert_eq!(qpos, plant.data().qpos());
        let payload = plant
            .scene()
            .bodies
            .iter()
            .position(|b| b == "payload")
            .unwrap();
        let p = &poses[payload * POSE_LEN..][..POSE_LEN];
        assert_eq!(&p[..3], &plant.data().xpos()[payload]);
        let norm: f64 = p[3..].iter().map(|q| q * q).sum();
        assert!((norm - 1.0).abs() < 1e-12, "unit quaternion, {norm}");
    }
}
