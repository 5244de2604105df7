//! The scene's prepared adjacency (`SceneAdjacency`, built once from the meshes) carried to
//! each projected frame, against the list built from the screen vertices (`Adjacency::build`):
//! every pair it keeps is a real shared edge (the two screen polygons share its two vertices
//! in opposite directions, equal in position, depth and colour), and its tags cover every
//! pixel the screen list tags — on random world meshes seen through random cameras (shared
//! and value-duplicated vertices, creases, face-normal shading, back faces, near clipping,
//! non-convex polygons), on every built-in scene, and on animation frames that reuse the
//! first frame's list. On the benchmark scenes nothing is lost: the two lists are equal.
//!
//! One case keeps a pair the screen list drops: another mesh with polygons on the same edge,
//! equal in value (the screen list sees an edge shared three or more ways). Depth and colour
//! are continuous across such an edge all the same, so only the pairs' validity is asserted
//! there.

use std::sync::Arc;

use glam::{Vec3, vec3};
use prefilter::geometry::adjacency::{Adjacency, NO_NEIGHBOUR};
use prefilter::geometry::tagging::{TagOptions, Tags};
use prefilter::geometry::{SceneAdjacency, ScreenScene, project};
use prefilter::scene::patterns;
use prefilter::scene::{Camera, Lighting, Material, Mesh, Scene};
use proptest::prelude::*;

/// Asserts the prepared list's contract on `screen`, a projection of the scene `prepared` was
/// built from: every pair is a real shared edge, and (with `superset`) every pixel the screen
/// list tags is tagged. Returns whether the two lists are equal.
fn assert_conservative(screen: &ScreenScene, prepared: &SceneAdjacency, superset: bool) -> bool {
    let derived = prepared.screen_adjacency(screen);
    let built = Adjacency::build(screen);
    for p in &screen.polygons {
        let n = p.vertices.len();
        for (e, &q) in derived.neighbours(p.id).iter().enumerate() {
            if q == NO_NEIGHBOUR {
                continue;
            }
            // A real shared edge, and the pair is symmetric.
            let (a, b) = (p.vertices[e], p.vertices[(e + 1) % n]);
            let other = &screen.polygons[q as usize];
            let m = other.vertices.len();
            let same = |x: &prefilter::geometry::ScreenVertex,
                        y: &prefilter::geometry::ScreenVertex| {
                (x.pos, x.z.to_bits(), x.color) == (y.pos, y.z.to_bits(), y.color)
            };
            let f = (0..m)
                .find(|&f| same(&other.vertices[f], &b) && same(&other.vertices[(f + 1) % m], &a));
            let f = f.unwrap_or_else(|| panic!("polygon {} edge {e}: {q} does not share it", p.id));
            assert_eq!(derived.neighbour(q, f), Some(p.id), "asymmetric pair");
        }
    }
    for r in [0.5, 1.5] {
        if !superset {
            break;
        }
        let by_prepared = Tags::build(screen, &derived, r, &TagOptions::DEFAULT);
        let by_screen = Tags::build(screen, &built, r, &TagOptions::DEFAULT);
        let w = screen.width as usize;
        if let Some(k) =
            (0..screen.pixel_count()).find(|&k| by_screen.pixels[k] && !by_prepared.pixels[k])
        {
            panic!(
                "pixel ({}, {}) tagged by the screen list only",
                k % w,
                k / w
            );
        }
    }
    same_neighbours(screen, &derived, &built)
}

/// Whether two lists of `screen` have the same neighbours (their weld counts are of different
/// vertex sets: the meshes' and the screen's).
fn same_neighbours(screen: &ScreenScene, a: &Adjacency, b: &Adjacency) -> bool {
    screen
        .polygons
        .iter()
        .all(|p| a.neighbours(p.id) == b.neighbours(p.id))
}

/// What happens to one grid triangle of a random world mesh.
#[derive(Clone, Copy, Debug)]
struct Cell {
    /// 0: shared vertices; 1: a new vertex index with the same values (welded by value); 2: a
    /// new index with another colour (a crease); 3: wound the other way (a back face or a
    /// fold); 4: the same triangle again (an edge shared three ways); 5: left out (a hole).
    split: u8,
    diagonal: bool,
}

#[derive(Clone, Debug)]
struct World {
    grid: (u32, u32),
    heights: Vec<u8>,
    cells: Vec<Cell>,
    normals: bool,
    colors: bool,
    lit: bool,
    double_sided: bool,
    /// A second mesh on the first one's vertex positions (cross-mesh coincidences).
    twin: bool,
    /// A non-convex quad in the middle (triangulated by the projection).
    dent: bool,
    /// Camera: 0 pixel orthographic, 1 perspective from above, 2 perspective with the near
    /// plane through the mesh.
    camera: u8,
    tilt: f32,
}

fn world() -> impl Strategy<Value = World> {
    (1u32..7, 1u32..6).prop_flat_map(|grid| {
        let verts = ((grid.0 + 1) * (grid.1 + 1)) as usize;
        let cells = (grid.0 * grid.1 * 2) as usize;
        (
            Just(grid),
            prop::collection::vec(0u8..4, verts),
            prop::collection::vec(
                (0u8..6, any::<bool>()).prop_map(|(split, diagonal)| Cell { split, diagonal }),
                cells,
            ),
            (any::<bool>(), any::<bool>(), any::<bool>(), any::<bool>()),
            (any::<bool>(), any::<bool>(), 0u8..3, -0.6f32..0.6),
        )
            .prop_map(
                |(
                    grid,
                    heights,
                    cells,
                    (normals, colors, lit, double_sided),
                    (twin, dent, camera, tilt),
                )| {
                    World {
                        grid,
                        heights,
                        cells,
                        normals,
                        colors,
                        lit,
                        double_sided,
                        twin,
                        dent,
                        camera,
                        tilt,
                    }
                },
            )
    })
}

const SIZE: (u32, u32) = (48, 40);

/// The world scene: a height field of `grid` cells over about the image (in world units of
/// pixels around the origin), its triangles treated as their [`Cell`]s say, `t` raising every
/// vertex (an animation that keeps the meshes).
fn build(w: &World, t: f32) -> Scene {
    let (nx, ny) = w.grid;
    let (width, height) = SIZE;
    let cell = vec3(56.0 / nx as f32, 48.0 / ny as f32, 1.0);
    let mut mesh = Mesh::new(0);
    let position = |i: u32, j: u32| {
        let k = (j * (nx + 1) + i) as usize;
        let h = f32::from(w.heights[k]);
        vec3(
            i as f32 * cell.x - 28.0,
            j as f32 * cell.y - 24.0,
            2.0 * h + t * (1.0 + 0.1 * h),
        )
    };
    let color = |k: usize| Vec3::splat(0.3 + 0.1 * f32::from(w.heights[k]));
    let push = |mesh: &mut Mesh, p: Vec3, c: Vec3| {
        if w.colors {
            mesh.push_colored_vertex(p, c)
        } else {
            mesh.push_vertex(p)
        }
    };
    for j in 0..=ny {
        for i in 0..=nx {
            let k = (j * (nx + 1) + i) as usize;
            push(&mut mesh, position(i, j), color(k));
        }
    }
    let grid_vertices = mesh.positions.len();
    let mut normals: Vec<Vec3> = (0..grid_vertices)
        .map(|k| vec3(0.1 * f32::from(w.heights[k]), 0.2, 1.0).normalize())
        .collect();
    for j in 0..ny {
        for i in 0..nx {
            let at = |i: u32, j: u32| j * (nx + 1) + i;
            let c = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
            let k = ((j * nx + i) * 2) as usize;
            let tris = if w.cells[k].diagonal {
                [[c[0], c[2], c[1]], [c[0], c[3], c[2]]]
            } else {
                [[c[0], c[3], c[1]], [c[1], c[3], c[2]]]
            };
            for (s, mut tri) in tris.into_iter().enumerate() {
                match w.cells[k + s].split {
                    1 | 2 => {
                        let v = tri[0] as usize;
                        let c = if w.cells[k + s].split == 1 {
                            color(v)
                        } else {
                            vec3(1.0, 0.0, 0.0)
                        };
                        let p = mesh.positions[v];
                        tri[0] = push(&mut mesh, p, c);
                        normals.push(if w.cells[k + s].split == 1 {
                            normals[v]
                        } else {
                            Vec3::Z
                        });
                    }
                    3 => tri.reverse(),
                    5 => continue,
                    _ => {}
                }
                mesh.push_polygon(&tri);
                if w.cells[k + s].split == 4 {
                    mesh.push_polygon(&tri);
                }
            }
        }
    }
    if w.dent {
        // An arrow-head quad, not convex, in front of the field.
        let base = mesh.positions.len() as u32;
        for p in [
            vec3(-6.0, -6.0, 20.0),
            vec3(6.0, -6.0, 20.0),
            vec3(0.0, -2.0, 20.0),
            vec3(-6.0, 6.0, 20.0),
        ] {
            push(&mut mesh, p, Vec3::ONE);
            normals.push(Vec3::Z);
        }
        mesh.push_polygon(&[base, base + 1, base + 2, base + 3]);
    }
    if w.normals {
        mesh.normals = Some(normals);
    }
    let material = Material {
        base_color: vec3(0.8, 0.7, 0.6),
        lit: w.lit,
        double_sided: w.double_sided,
        emissive: Vec3::ZERO,
        alpha: prefilter::scene::Alpha::OPAQUE,
    };
    let mut meshes = vec![mesh.clone()];
    if w.twin {
        let mut twin = mesh;
        twin.indices
            .truncate(twin.offsets[twin.polygon_count().min(3)] as usize);
        twin.offsets.truncate(twin.polygon_count().min(3) + 1);
        meshes.push(twin);
    }
    let camera = match w.camera {
        0 => Camera::pixel_orthographic(width, height),
        1 => Camera::look_at(vec3(w.tilt * 20.0, -10.0, 80.0), Vec3::ZERO, 0.9, 1.0, None),
        _ => Camera::look_at(
            vec3(w.tilt * 10.0, -30.0, 6.0),
            vec3(0.0, 10.0, 2.0),
            1.2,
            2.0,
            Some(200.0),
        ),
    };
    Scene {
        meshes,
        materials: vec![material],
        camera,
        lighting: Lighting::default(),
        background: Vec3::ZERO,
        width,
        height,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn prepared_adjacency_is_conservative_on_random_worlds(w in world(), t in 0.0f32..3.0) {
        let scene = build(&w, 0.0);
        let prepared = SceneAdjacency::build(&scene);
        prop_assert!(prepared.fits(&scene));
        let screen = project(&scene, SIZE.0, SIZE.1);
        assert_conservative(&screen, &prepared, !w.twin);
        // A later frame of the same meshes reuses the first frame's list.
        let later = build(&w, t);
        prop_assert!(prepared.fits(&later));
        assert_conservative(&project(&later, SIZE.0, SIZE.1), &prepared, !w.twin);
    }
}

#[test]
fn random_worlds_reach_every_case() {
    // The generator reaches what the property is about: pairs kept, pairs lost to the screen
    // test, and lists equal to the screen's.
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut kept, mut equal, mut differ) = (0, 0, 0);
    for _ in 0..64 {
        use proptest::strategy::ValueTree;
        let w = world().new_tree(&mut runner).unwrap().current();
        let scene = build(&w, 0.0);
        let screen = project(&scene, SIZE.0, SIZE.1);
        let prepared = SceneAdjacency::build(&scene);
        let derived = prepared.screen_adjacency(&screen);
        kept += screen
            .polygons
            .iter()
            .flat_map(|p| derived.neighbours(p.id))
            .filter(|&&q| q != NO_NEIGHBOUR)
            .count();
        if assert_conservative(&screen, &prepared, !w.twin) {
            equal += 1;
        } else {
            differ += 1;
        }
    }
    assert!(
        kept > 0 && equal > 0 && differ > 0,
        "{kept} {equal} {differ}"
    );
}

#[test]
fn other_meshes_do_not_fit() {
    let p = patterns::find("tessellated-plane").unwrap();
    let scene = (p.build)(64, 64, 0.0);
    let prepared = SceneAdjacency::build(&scene);
    assert!(prepared.fits(&scene));
    let mut fewer = scene.clone();
    fewer.meshes[0].offsets.pop();
    assert!(!prepared.fits(&fewer));
    let mut other = scene.clone();
    other.meshes[0].indices.swap(0, 1);
    assert!(!prepared.fits(&other));
    let mut more = scene;
    more.meshes.push(Mesh::new(0));
    assert!(!prepared.fits(&more));
}

#[test]
fn prepared_adjacency_is_conservative_on_builtin_scenes_and_their_frames() {
    for p in patterns::all() {
        let (w, h) = (96, 72);
        let scene = (p.build)(w, h, 0.0);
        let prepared = SceneAdjacency::build(&scene);
        assert_conservative(&project(&scene, w, h), &prepared, true);
        let later = (p.build)(w, h, 1.7);
        if prepared.fits(&later) {
            assert_conservative(&project(&later, w, h), &prepared, true);
        }
    }
}

#[test]
fn nothing_is_lost_on_the_benchmark_scenes() {
    for name in [
        "mesh-field",
        "faceted-field",
        "layers-20k",
        "tessellated-plane",
        "crease-mesh",
    ] {
        let (w, h) = (320, 180);
        let scene = (patterns::find(name).unwrap().build)(w, h, 0.4);
        let prepared = SceneAdjacency::build(&scene);
        let screen = project(&scene, w, h);
        assert!(assert_conservative(&screen, &prepared, true), "{name}");
        // And through `Adjacency::of`, as the methods read it.
        let attached = screen.clone().with_adjacency(Arc::new(prepared));
        let of = Adjacency::of(&attached);
        assert!(
            same_neighbours(&screen, &of, &Adjacency::build(&screen)),
            "{name}"
        );
    }
}

#[test]
fn the_screen_pass_is_the_same_for_1_2_and_4_threads() {
    let scene = (patterns::find("mesh-field").unwrap().build)(640, 360, 0.0);
    let prepared = SceneAdjacency::build(&scene);
    let screen = project(&scene, 640, 360);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| prepared.screen_adjacency(&screen))
    };
    let one = run(1);
    assert_eq!(run(2), one);
    assert_eq!(run(4), one);
}
