//! Step 7's seams: the sides welded onto the form-found torso, and the dihedral across the
//! interface measured.

use glam::DVec3;

use super::details::StitchDetails;
use crate::geom::det;
use crate::mesh::{FaceId, Mesh, StableId};
use crate::shape::sides::Sides;
use crate::shape::torso::Torso;
use crate::topology::Surface;

/// Welds the sides onto a torso surface (torso vertices keep their indices and ids).
fn weld_parts(dr: &Surface, s: &Sides) -> Result<Surface, String> {
    let n = dr.positions.len();
    let mut positions = dr.positions.clone();
    positions.extend_from_slice(&s.surface.positions);
    let mut tris = dr.mesh.triangles();
    tris.extend(s.surface.mesh.triangles().iter().map(|t| t.map(|i| i + n as u32)));
    let welded = crate::mesh::weld::weld(&positions, &tris, 1e-6);
    if welded.map[..n].iter().enumerate().any(|(i, m)| *m as usize != i) {
        return Err("two torso nodes coincide".into());
    }
    let mut v_uid: Vec<StableId> = dr.mesh.vertex_uids().to_vec();
    StableId::append_fresh(&mut v_uid, welded.positions.len() - n);
    let mut f_uid: Vec<StableId> = dr.mesh.face_uids().to_vec();
    StableId::append_fresh(&mut f_uid, s.surface.mesh.face_count());
    let mesh = crate::mesh::Mesh::from_triangles_with_ids(
        welded.positions.len(),
        &welded.triangles,
        v_uid,
        f_uid,
    )
    .map_err(|e| e.to_string())?;
    let m = Surface { mesh, positions: welded.positions };
    Ok(m)
}

/// M's positions (the sides welded onto a form-found torso, [`weld_parts`]) with the
/// torso's own before form finding: with M's mesh, what welding the sides onto the torso
/// itself gives, for a weld and a half-edge build less. Form finding moves no interface
/// node (the perimeter is locked) and the weld merges only the sides' top row into the
/// interface, so both welds merge the same nodes into the same torso vertices and keep the
/// same side vertices; only the torso's positions differ.
fn with_torso_positions(m: &Surface, torso: &Surface) -> Vec<DVec3> {
    let n = torso.positions.len();
    torso.positions.iter().chain(&m.positions[n..]).copied().collect()
}

/// Seam edges (consecutive interface nodes): how many are open, and the dihedral angle
/// across each closed one, degrees.
fn seam_kinks(mesh: &Mesh, x: &[DVec3], torso: &Torso) -> (usize, Vec<f64>) {
    let mut open = 0;
    let mut kinks = Vec::new();
    let normal = |f: FaceId| crate::geom::unit_normal(mesh.face_vertices(f).map(|v| x[v.index()]));
    let k = torso.interface.len();
    for i in 0..k {
        let (a, b) = (torso.interface[i], torso.interface[(i + 1) % k]);
        let Some(h) = mesh.outgoing(a).find(|h| mesh.head(*h) == b) else {
            open += 1;
            continue;
        };
        match (mesh.face(h), mesh.face(h.twin())) {
            (Some(f), Some(g)) => kinks.push(det::angle_between(normal(f), normal(g)).to_degrees()),
            _ => open += 1,
        }
    }
    (open, kinks)
}

/// Welds M_s onto M_DR and checks the seams: every interface edge must have a face on each
/// side, and the dihedral kink across them is measured. Returns M, the number of its
/// vertices that come from the torso, and the seam's figures.
pub fn stitch(
    dr: &Surface,
    s: &Sides,
    torso: &Torso,
) -> Result<(Surface, usize, StitchDetails), String> {
    let n = dr.positions.len();
    let m = weld_parts(dr, s)?;
    let merged = dr.positions.len() + s.surface.positions.len() - m.positions.len();

    let (open, kinks) = seam_kinks(&m.mesh, &m.positions, torso);
    if open > 0 {
        return Err(format!("{open} seam edges left open"));
    }
    // For scale: the same dihedral across M_s's own row edges (the faceting of the smooth
    // profile between rows); a seam kink near it means the seam is as smooth as the parts
    // it joins. And the seam before form finding, where z_p's P1 makes it tangent.
    let before = with_torso_positions(&m, &torso.surface);
    let (_, before_kinks) = seam_kinks(&m.mesh, &before, torso);
    let before_mean = before_kinks.iter().sum::<f64>() / before_kinks.len().max(1) as f64;
    let before_max = before_kinks.iter().copied().fold(0.0, f64::max);
    let sm = &s.surface;
    let side_kinks: Vec<f64> = sm
        .mesh
        .edges()
        .filter(|e| {
            let [a, b] = sm.mesh.edge_vertices(*e);
            !sm.mesh.is_boundary_edge(*e)
                && (sm.positions[a.index()].z - sm.positions[b.index()].z).abs() < 1e-9
        })
        .map(|e| {
            let h = e.halfedge();
            let (f, g) =
                (sm.mesh.face(h).expect("interior"), sm.mesh.face(h.twin()).expect("interior"));
            det::angle_between(face_normal(sm, f), face_normal(sm, g)).to_degrees()
        })
        .collect();
    let side_mean = side_kinks.iter().sum::<f64>() / side_kinks.len().max(1) as f64;
    let side_max = side_kinks.iter().copied().fold(0.0, f64::max);
    let loops = m.mesh.boundary_loops().len();
    let max = kinks.iter().copied().fold(0.0, f64::max);
    let mean = kinks.iter().sum::<f64>() / kinks.len().max(1) as f64;
    let details = StitchDetails {
        welded_nodes: merged,
        seam_edges: kinks.len(),
        open_seam_edges: open,
        boundary_loops: loops,
        max_seam_kink_deg: max,
        mean_seam_kink_deg: mean,
        sides_row_max_kink_deg: side_max,
        sides_row_mean_kink_deg: side_mean,
        mean_seam_kink_before_relaxation_deg: before_mean,
        max_seam_kink_before_relaxation_deg: before_max,
        ..Default::default()
    };
    Ok((m, n, details))
}

/// The unit normal of face `f`.
pub fn face_normal(s: &Surface, f: crate::mesh::FaceId) -> DVec3 {
    crate::geom::unit_normal(s.mesh.face_vertices(f).map(|v| s.positions[v.index()]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::{run, Level};

    /// The seam before form finding is M with the torso's positions: the same surface,
    /// bit for bit, as welding the sides onto the torso, on both scenarios.
    #[test]
    fn m_with_the_torso_positions_is_the_sides_welded_onto_the_torso() {
        for sc in [crate::scenario::small(), crate::scenario::airport()] {
            let model = run(&sc, Level::Review, &mut |_| {}).unwrap();
            let (torso, sides) = (&model.torso.surface, &model.sides);
            let m = weld_parts(&model.relaxed, sides).unwrap();
            let welded = weld_parts(torso, sides).unwrap();
            assert_eq!(with_torso_positions(&m, torso), welded.positions, "{}", sc.name);
            assert_eq!(m.mesh, welded.mesh, "{}", sc.name);
        }
    }
}
