//! Smooth surfaces as the path tracer reads them (`reference/src/truth`), shared with the
//! host's photons (`crate::caustics`) so that both bend light alike: the normals at a hit,
//! mirror reflection, and a dielectric's refraction with its Fresnel reflectance. Floating
//! point: the truth and host preparation only, never a kernel.

use glam::Vec3;

/// The geometric and shading normals at a hit on a triangle of unit winding normal `winding`
/// and vertex normals `vertex_normals`, at the barycentric weights `(w1, w2)` of its second
/// and third vertices, both turned to face the ray `dir` arrived along (surfaces are
/// two-sided); and whether it came from the winding's front.
pub fn facing_normals(
    winding: Vec3,
    vertex_normals: [Vec3; 3],
    (w1, w2): (f32, f32),
    dir: Vec3,
) -> (Vec3, Vec3, bool) {
    let [n0, n1, n2] = vertex_normals;
    let ns = (n0 * (1.0 - w1 - w2) + n1 * w1 + n2 * w2).normalize_or(winding);
    let front = winding.dot(dir) < 0.0;
    let ng = if front { winding } else { -winding };
    let ns = if ns.dot(ng) < 0.0 { -ns } else { ns };
    (ng, ns, front)
}

/// `wo` mirrored about the unit normal `n` (both leaving the surface).
pub fn reflect(wo: Vec3, n: Vec3) -> Vec3 {
    2.0 * n.dot(wo) * n - wo
}

/// Light leaving along `wo` through a smooth dielectric surface of unit normal `n` (on `wo`'s
/// side), `eta` the ratio of the indices on `wo`'s side and the other: the Fresnel reflectance
/// (unpolarized) and the refracted direction, or `None` on total internal reflection.
pub fn refract(wo: Vec3, n: Vec3, eta: f32) -> Option<(f32, Vec3)> {
    let cos_i = n.dot(wo).clamp(0.0, 1.0);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let fresnel = 0.5 * (rs * rs + rp * rp);
    Some((fresnel, (-eta * wo + (eta * cos_i - cos_t) * n).normalize()))
}
