//! Meshes bundled with the crate (credits in `assets/meshes/CREDITS.md`).

use glam::DVec3;

use crate::mesh::Mesh;

const BUNNY_OBJ: &str = include_str!("../../assets/meshes/bunny.obj");

/// The Stanford bunny, low resolution: 1 839 vertices, 3 674 triangles, closed (genus 0).
/// Public domain (Stanford 3D Scanning Repository, via the npm
/// package `bunny`).
pub fn stanford_bunny() -> Mesh {
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    for line in BUNNY_OBJ.lines() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let c: Vec<f64> = words.filter_map(|w| w.parse().ok()).collect();
                positions.push(DVec3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                let c: Vec<u32> = words.filter_map(|w| w.parse::<u32>().ok()).map(|i| i - 1).collect();
                faces.push([c[0], c[1], c[2]]);
            }
            _ => {}
        }
    }
    Mesh::new(positions, faces).expect("the bundled bunny is a valid mesh")
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_bunny_loads_closed_and_manifold() {
        let bunny = super::stanford_bunny();
        assert_eq!((bunny.vertex_count(), bunny.face_count()), (1839, 3674));
        assert_eq!(bunny.edge_kind_counts(), (0, 5511, 0));
    }
}
