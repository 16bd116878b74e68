//! A configuration of the discretised backbone: `[x, y, x', y']` per node, base node first.

use nalgebra::{RealField, Vector2, Vector4};

/// Node coordinates of a backbone with at most `N` nodes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config<T, const N: usize> {
    pub(crate) q: [Vector4<T>; N],
    pub(crate) len: usize,
    /// Length of the tip plate, m: the tip is this far along the last node's unit tangent
    /// (set by the solver; 0 for a configuration built from nodes alone).
    pub(crate) tip_plate_m: T,
}

impl<T: RealField + Copy, const N: usize> Config<T, N> {
    /// Builds a configuration from node coordinates. `None` when there are more than `N` nodes,
    /// fewer than two, or a coordinate is not finite.
    pub fn from_nodes(nodes: &[Vector4<T>]) -> Option<Self> {
        if nodes.len() < 2
            || nodes.len() > N
            || !nodes.iter().all(|n| n.iter().all(|v| v.is_finite()))
        {
            return None;
        }
        let mut q = [Vector4::zeros(); N];
        q[..nodes.len()].copy_from_slice(nodes);
        Some(Config {
            q,
            len: nodes.len(),
            tip_plate_m: T::zero(),
        })
    }

    /// The nodes, base first; each is `[x, y, x', y']` (m, m, 1, 1).
    pub fn nodes(&self) -> &[Vector4<T>] {
        &self.q[..self.len]
    }

    /// Tip position `(x, y)`, m: the far end of the tip plate (the last node itself when the
    /// robot has none).
    pub fn tip_position_m(&self) -> Vector2<T> {
        let t = self.q[self.len - 1];
        let r = Vector2::new(t[0], t[1]);
        if self.tip_plate_m == T::zero() {
            return r;
        }
        let u = Vector2::new(t[2], t[3]);
        r + u * (self.tip_plate_m / u.norm())
    }

    /// Tip direction `atan2(y', x')`, rad, in (−π, π].
    pub fn tip_angle_rad(&self) -> T {
        let t = self.q[self.len - 1];
        t[3].atan2(t[2])
    }

    /// Largest `| |r'| − 1 |` over the nodes: how far the backbone stretches or shortens.
    /// The model stands for a nearly inextensible middle layer, so a value beyond about
    /// 1e-2 means the loads are outside what it describes (e.g. an absurd payload).
    pub fn max_stretch(&self) -> T {
        self.nodes().iter().fold(T::zero(), |m, q| {
            m.max(((q[2] * q[2] + q[3] * q[3]).sqrt() - T::one()).abs())
        })
    }

    /// Tangent angle at node `k`, rad.
    pub fn node_angle_rad(&self, k: usize) -> T {
        let t = self.q[k];
        t[3].atan2(t[2])
    }
}
