//! Rigid end plates ([end plates](crate::model#end-plates)): a plate of length `d` after a
//! section's flexible part lies along the unit tangent `t = r'/|r'|` of the section's last
//! node, so its far end is `r + d·t` and the next element's first node is that point with the
//! slope `r'` unchanged. The shared node stays the unknown; the next element sees it through
//! the map `T(q) = [r + d·t, r']`, whose chain rule keeps the tangent block-tridiagonal.

use nalgebra::{Matrix2, Matrix4, RealField, Vector2, Vector4};

use crate::config::Config;
use crate::element_accurate::Expanded;
use crate::scalar::c;
use crate::tridiag::BlockTridiag;

use super::system::{LoadState, Solver};

/// The unit tangent of `u`, its Jacobian `∂t/∂u = (I − t tᵀ)/|u|` (symmetric), and
/// `Σ_k w_k ∂²t_k/∂u²` for a weight vector `w`.
pub(crate) fn tangent_terms<T: RealField + Copy>(
    u: Vector2<T>,
    w: Vector2<T>,
) -> (Vector2<T>, Matrix2<T>, Matrix2<T>) {
    let n2 = u.dot(&u);
    let n = n2.sqrt();
    let n3 = n2 * n;
    let t = u / n;
    let a = (Matrix2::identity() - t * t.transpose()) / n;
    let wu = w.dot(&u);
    // ∂²t_k/∂u_i∂u_j = −(δ_ki u_j + δ_kj u_i + δ_ij u_k)/|u|³ + 3 u_k u_i u_j/|u|⁵.
    let h = -(w * u.transpose() + u * w.transpose() + Matrix2::identity() * wu) / n3
        + u * u.transpose() * (c::<T>(3.0) * wu / (n3 * n2));
    (t, a, h)
}

/// `T(q) = [r + d·t, r']`: the far end of a plate of length `d` on node `q`.
pub(crate) fn far_end<T: RealField + Copy>(q: &Vector4<T>, d: T) -> Vector4<T> {
    let u = Vector2::new(q[2], q[3]);
    let p = Vector2::new(q[0], q[1]) + u * (d / u.norm());
    Vector4::new(p.x, p.y, q[2], q[3])
}

/// An element's gradient `ga` and Hessian blocks `haa`, `hab` on its mapped first node,
/// pulled back to the node itself: `Jᵀga`, `JᵀhaaJ + d·Σ_k ga_k ∂²t_k/∂u²` (on the slope
/// block), `Jᵀhab`.
pub(crate) fn pull_back<T: RealField + Copy>(
    qa: &Vector4<T>,
    d: T,
    ga: &Vector4<T>,
    haa: &Matrix4<T>,
    hab: &Matrix4<T>,
) -> (Vector4<T>, Matrix4<T>, Matrix4<T>) {
    let (j, h) = map_jacobian(qa, d, Vector2::new(ga[0], ga[1]));
    let jt = j.transpose();
    let mut aa = jt * haa * j;
    let mut s = aa.fixed_view_mut::<2, 2>(2, 2);
    s += h;
    (jt * ga, aa, jt * hab)
}

/// The Jacobian `∂T/∂q = [[I, d·A], [0, I]]` and the Hessian term `d·Σ_k g_k ∂²t_k/∂u²`
/// of a gradient `g` (on the mapped position) pulled back through the map.
fn map_jacobian<T: RealField + Copy>(
    q: &Vector4<T>,
    d: T,
    g: Vector2<T>,
) -> (Matrix4<T>, Matrix2<T>) {
    let (_, a, h) = tangent_terms(Vector2::new(q[2], q[3]), g);
    let mut j = Matrix4::identity();
    j.fixed_view_mut::<2, 2>(0, 2).copy_from(&(a * d));
    (j, h * d)
}

impl<T: RealField + Copy, const N: usize> Solver<T, N> {
    /// Length of the plate before element `el`'s first node (0 unless it starts a section
    /// after a plate).
    #[inline]
    pub(crate) fn plate_before(&self, el: usize) -> T {
        self.joint_plate[el]
    }

    /// Element `el`'s elastic gradient (and with `hess`, its Hessian blocks) through the
    /// plate map of its first node, which must have a plate before it.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn mapped_elastic(
        &self,
        el: usize,
        qa: &Vector4<T>,
        qb: &Vector4<T>,
        ga: &mut Vector4<T>,
        gb: &mut Vector4<T>,
        hess: Option<(&mut Matrix4<T>, &mut Matrix4<T>, &mut Matrix4<T>)>,
        r: Option<&Expanded<T>>,
    ) {
        let d = self.joint_plate[el];
        let qm = far_end(qa, d);
        let mut gm = Vector4::zeros();
        match hess {
            Some((oaa, oab, obb)) => {
                let (mut haa, mut hab) = (Matrix4::zeros(), Matrix4::zeros());
                self.tables[el]
                    .accumulate_elastic_about(&qm, qb, &mut gm, gb, &mut haa, &mut hab, obb, r);
                let (g, aa, ab) = pull_back(qa, d, &gm, &haa, &hab);
                *ga += g;
                *oaa += aa;
                *oab += ab;
            }
            None => {
                self.tables[el].accumulate_gradient_about(&qm, qb, &mut gm, gb, r);
                let (_, a, _) = tangent_terms(Vector2::new(qa[2], qa[3]), Vector2::zeros());
                let gs = a * Vector2::new(gm[0], gm[1]) * d;
                *ga += Vector4::new(gm[0], gm[1], gm[2] + gs.x, gm[3] + gs.y);
            }
        }
    }

    /// The plates' part of the load gradient: each plate's weight at its middle, the weight
    /// of the element after it seen through the map, and the tip load at the tip plate's far
    /// end. `out`'s entry 0 is node `first`; `hess` takes the Hessian (free-node indexing).
    pub(crate) fn plate_load_gradient(
        &self,
        q: &Config<T, N>,
        st: &LoadState<T>,
        first: usize,
        out: &mut [Vector4<T>],
        mut hess: Option<&mut BlockTridiag<T, N>>,
    ) {
        let count = self.robot.sections().len();
        for i in 0..count {
            let (d, weight) = self.plates[i];
            if d == T::zero() && weight == T::zero() {
                continue;
            }
            let node = self.section_nodes[i].1;
            let Some(j) = node.checked_sub(first) else {
                continue;
            };
            let w = st.gravity * weight;
            // Energy w·y + Lᵀt with L the sum of (lever × downward-positive force) terms.
            let mut lever = Vector2::new(T::zero(), w * d * c(0.5));
            if i + 1 < count {
                let g = self.tables[node].gravity_gradient();
                lever.y += st.gravity * g[0] * d;
            } else {
                lever -= st.force * d;
            }
            out[j][1] += w;
            let v = q.q[node];
            let (_, a, h) = tangent_terms(Vector2::new(v[2], v[3]), lever);
            let g = a * lever;
            out[j][2] += g.x;
            out[j][3] += g.y;
            if let Some(k) = hess.as_deref_mut() {
                let mut s = k.diag[j].fixed_view_mut::<2, 2>(2, 2);
                s += h;
            }
        }
    }

    /// The plates' part of the energy (see [`Solver::plate_load_gradient`]), J.
    pub(crate) fn plate_energy(&self, q: &Config<T, N>, st: &LoadState<T>) -> T {
        let count = self.robot.sections().len();
        let mut e = T::zero();
        for i in 0..count {
            let (d, weight) = self.plates[i];
            let node = self.section_nodes[i].1;
            let mid = far_end(&q.q[node], d * c(0.5));
            e += st.gravity * weight * mid[1];
            if i + 1 == count && d != T::zero() {
                let tip = far_end(&q.q[node], d);
                e -= st.force.x * (tip[0] - q.q[node][0]) + st.force.y * (tip[1] - q.q[node][1]);
            }
        }
        e
    }
}
