//! The UV islands of a low mesh ([`uv_islands`]): what `--uv-islands` colours, one colour an
//! island.

use super::Mesh;
use std::collections::HashMap;

/// Per triangle of `mesh`, its UV island, and how many there are: two triangles are in one
/// island where they share an edge whose two ends have the same position and the same UV in
/// both (so a UV seam splits an island, and mirrored halves stacked in UV space stay apart).
/// Islands are numbered by their first triangle.
pub fn uv_islands(mesh: &Mesh) -> (Vec<u32>, u32) {
    let tris = mesh.triangles();
    let mut parent: Vec<u32> = (0..tris as u32).collect();
    fn root(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            parent[i as usize] = parent[parent[i as usize] as usize];
            i = parent[i as usize];
        }
        i
    }
    let key = |c: usize| {
        let (p, uv) = (mesh.positions[c], mesh.uvs[c]);
        [p[0], p[1], p[2], uv[0], uv[1]].map(|v| (v + 0.0).to_bits())
    };
    let mut edges: HashMap<([u32; 5], [u32; 5]), u32> = HashMap::with_capacity(3 * tris);
    for t in 0..tris {
        for k in 0..3 {
            let (a, b) = (key(3 * t + k), key(3 * t + (k + 1) % 3));
            let e = if a <= b { (a, b) } else { (b, a) };
            match edges.get(&e) {
                Some(&other) => {
                    let (x, y) = (root(&mut parent, other), root(&mut parent, t as u32));
                    parent[x.max(y) as usize] = x.min(y);
                }
                None => {
                    edges.insert(e, t as u32);
                }
            }
        }
    }
    let mut number = vec![u32::MAX; tris];
    let mut count = 0;
    let islands = (0..tris as u32)
        .map(|t| {
            let r = root(&mut parent, t) as usize;
            if number[r] == u32::MAX {
                number[r] = count;
                count += 1;
            }
            number[r]
        })
        .collect();
    (islands, count)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seam_splits_and_an_edge_joins() {
        // Two quads (four triangles): the first two share an edge, the third shares positions
        // with the second but not its UVs.
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [2.0, 0.0, 0.0]];
        let tri = |a: usize, b: usize, c: usize, uv: [[f32; 2]; 3]| (vec![p[a], p[b], p[c]], uv.to_vec());
        let parts = [
            tri(0, 1, 2, [[0.0, 0.0], [0.5, 0.0], [0.5, 0.5]]),
            tri(0, 2, 3, [[0.0, 0.0], [0.5, 0.5], [0.0, 0.5]]),
            tri(1, 4, 2, [[0.6, 0.0], [0.9, 0.0], [0.6, 0.5]]),
        ];
        let mut m = Mesh::default();
        for (pp, uv) in parts {
            m.positions.extend(pp);
            m.uvs.extend(uv);
        }
        assert_eq!(uv_islands(&m), (vec![0, 0, 1], 2));
    }
}
