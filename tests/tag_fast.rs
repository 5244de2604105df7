//! The fast tag phase (`Adjacency::build`, `Tags::build`) against its naive twins
//! (`build_naive`): the same adjacency, the same edge tags, counts and tagged-pixel bit set,
//! on random meshes (shared vertices, duplicates by key and by value, creases, colour
//! boundaries, back faces, edges shared by three polygons, interpenetrating pairs) and on
//! every built-in scene; and the same result under 1, 2 and 4 rayon threads.

use glam::{DVec2, Vec3};
use prefilter::geometry::adjacency::Adjacency;
use prefilter::geometry::clip;
use prefilter::geometry::tagging::{TagOptions, Tags};
use prefilter::geometry::{
    ColorPlane, Facing, Plane, ScreenPolygon, ScreenScene, ScreenVertex, project,
};
use prefilter::scene::patterns;
use proptest::prelude::*;
use proptest::strategy::ValueTree;

fn screen(name: &str, w: u32, h: u32) -> ScreenScene {
    let p = patterns::find(name).unwrap_or_else(|| panic!("no scene {name}"));
    project(&(p.build)(w, h, 0.37), w, h)
}

/// Asserts that the fast and naive builds agree on `scene`, with a readable first difference.
fn assert_same(scene: &ScreenScene, radius: f64, options: &TagOptions) -> Tags {
    let fast = Adjacency::build(scene);
    let naive = Adjacency::build_naive(scene);
    assert_eq!(
        fast.welded_vertices, naive.welded_vertices,
        "welded vertices"
    );
    for p in &scene.polygons {
        assert_eq!(
            fast.neighbours(p.id),
            naive.neighbours(p.id),
            "polygon {}",
            p.id
        );
    }
    assert_eq!(fast, naive);
    let tags = Tags::build(scene, &fast, radius, options);
    let reference = Tags::build_naive(scene, &naive, radius, options);
    assert_eq!(
        (
            tags.tagged_edges,
            tags.small_polygons,
            tags.intersection_lines
        ),
        (
            reference.tagged_edges,
            reference.small_polygons,
            reference.intersection_lines
        ),
        "counts"
    );
    if let Some(k) = (0..scene.pixel_count()).find(|&k| tags.pixels[k] != reference.pixels[k]) {
        let w = scene.width as usize;
        panic!(
            "pixel ({}, {}): fast {} naive {}",
            k % w,
            k / w,
            tags.pixels[k],
            reference.pixels[k]
        );
    }
    assert_eq!(tags, reference);
    tags
}

/// A vertex on a quarter-pixel lattice (so that random vertices coincide exactly).
fn vertex(pos: DVec2, z: f64, color: Vec3, key: u32) -> ScreenVertex {
    ScreenVertex { pos, z, color, key }
}

/// Appends a polygon through `vertices` (reordered screen-clockwise), with the depth plane
/// through them; skips degenerate ones. Keeps the id invariant.
fn push(scene: &mut ScreenScene, mut vertices: Vec<ScreenVertex>, facing: Facing) {
    let pts: Vec<DVec2> = vertices.iter().map(|v| v.pos).collect();
    let area = clip::signed_area(&pts);
    if area == 0.0 || !clip::is_convex(&pts) {
        return;
    }
    if area < 0.0 {
        vertices.reverse();
    }
    let fit: Vec<(DVec2, f64)> = vertices.iter().map(|v| (v.pos, v.z)).collect();
    let id = scene.polygons.len() as u32;
    scene.polygons.push(ScreenPolygon {
        id,
        surface: 0,
        source: id,
        facing,
        depth: Plane::fit(&fit),
        color: ColorPlane::constant(vertices[0].color),
        vertices,
        textures: None,
        alpha: 1.0,
    });
}

/// What happens to one grid triangle of a random mesh.
#[derive(Clone, Copy, Debug)]
struct Cell {
    /// 0: shared vertices; 1: a fresh key with the same value (welded by value); 2: a fresh
    /// key and another colour (a crease); 3: the shared key with another colour (a crease on
    /// a shared index, as flat shading makes; welded only to other such vertices); 4: the
    /// same triangle again (edges shared three ways).
    split: u8,
    back: bool,
    diagonal: bool,
}

fn cell() -> impl Strategy<Value = Cell> {
    (0u8..5, prop::bool::weighted(0.15), any::<bool>()).prop_map(|(split, back, diagonal)| Cell {
        split,
        back,
        diagonal,
    })
}

/// A free triangle: three lattice points and depths, keys perhaps colliding with the grid's.
type Loose = [(i32, i32, u8, Option<u32>); 3];

fn loose() -> impl Strategy<Value = Loose> {
    let corner = || {
        (
            -8i32..264,
            -8i32..264,
            0u8..8,
            prop::option::weighted(0.2, 0u32..40),
        )
    };
    [corner(), corner(), corner()]
}

#[derive(Clone, Debug)]
struct Mesh {
    size: (u32, u32),
    grid: (u32, u32),
    jitter: Vec<(i8, i8, u8)>,
    cells: Vec<Cell>,
    loose: Vec<Loose>,
    /// Fresh keys right after the grid's (dense: the weld's table) or far beyond (sparse: its
    /// sort).
    dense: bool,
}

fn mesh() -> impl Strategy<Value = Mesh> {
    ((8u32..72, 8u32..72), (1u32..7, 1u32..6)).prop_flat_map(|(size, grid)| {
        let verts = ((grid.0 + 1) * (grid.1 + 1)) as usize;
        let cells = (grid.0 * grid.1 * 2) as usize;
        (
            Just(size),
            Just(grid),
            prop::collection::vec((-3i8..4, -3i8..4, 0u8..6), verts),
            prop::collection::vec(cell(), cells),
            prop::collection::vec(loose(), 0..10),
            any::<bool>(),
        )
            .prop_map(|(size, grid, jitter, cells, loose, dense)| Mesh {
                size,
                grid,
                jitter,
                cells,
                loose,
                dense,
            })
    })
}

/// The scene of a random mesh: a jittered grid of shared vertices over (and past) the image,
/// each cell two triangles treated as its [`Cell`] says, then the loose triangles.
fn build(m: &Mesh) -> ScreenScene {
    let (w, h) = m.size;
    let mut s = ScreenScene::new(w, h, Vec3::ZERO);
    let (nx, ny) = m.grid;
    let cell = DVec2::new(
        f64::from(w + 4) / f64::from(nx),
        f64::from(h + 4) / f64::from(ny),
    );
    let grid_vertex = |i: u32, j: u32| {
        let k = (j * (nx + 1) + i) as usize;
        let (dx, dy, dz) = m.jitter[k];
        let p = DVec2::new(f64::from(i), f64::from(j)) * cell - 2.0
            + DVec2::new(f64::from(dx), f64::from(dy)) * 0.25;
        let z = 0.4 + 0.05 * f64::from(dz);
        vertex(
            (p * 4.0).round() / 4.0,
            z,
            Vec3::splat(0.5 + 0.05 * f32::from(dz)),
            k as u32,
        )
    };
    let mut fresh = if m.dense {
        (nx + 1) * (ny + 1)
    } else {
        1_000_000
    };
    for j in 0..ny {
        for i in 0..nx {
            let c = [
                grid_vertex(i, j),
                grid_vertex(i + 1, j),
                grid_vertex(i + 1, j + 1),
                grid_vertex(i, j + 1),
            ];
            let k = ((j * nx + i) * 2) as usize;
            let d = m.cells[k].diagonal;
            let tris = if d {
                [[c[0], c[1], c[2]], [c[0], c[2], c[3]]]
            } else {
                [[c[0], c[1], c[3]], [c[1], c[2], c[3]]]
            };
            for (t, mut tri) in tris.into_iter().enumerate() {
                let Cell { split, back, .. } = m.cells[k + t];
                match split {
                    1 => {
                        tri[0].key = fresh;
                        fresh += 1;
                    }
                    2 => {
                        tri[1].key = fresh;
                        tri[1].color = Vec3::new(1.0, 0.0, 0.0);
                        fresh += 1;
                    }
                    3 => tri[2].color = Vec3::new(0.0, 1.0, 0.0),
                    _ => {}
                }
                let facing = if back { Facing::Back } else { Facing::Front };
                push(&mut s, tri.to_vec(), facing);
                if split == 4 {
                    push(&mut s, tri.to_vec(), facing);
                }
            }
        }
    }
    for pts in &m.loose {
        let scale = DVec2::new(f64::from(w), f64::from(h)) / 256.0;
        let tri = pts
            .iter()
            .map(|&(x, y, z, key)| {
                let p = (DVec2::new(f64::from(x), f64::from(y)) * scale * 4.0).round() / 4.0;
                let k = key.unwrap_or_else(|| {
                    fresh += 1;
                    fresh
                });
                vertex(p, 0.3 + 0.07 * f64::from(z), Vec3::ONE, k)
            })
            .collect();
        push(&mut s, tri, Facing::Front);
    }
    s
}

fn options() -> impl Strategy<Value = (f64, TagOptions)> {
    (
        prop::sample::select(vec![0.5, 0.75, 1.0, 1.5, 2.0]),
        0.0f64..4.0,
        0.0f64..2.0,
        prop::bool::weighted(0.8),
        prop::sample::select(vec![f64::INFINITY, 0.0, 0.01]),
    )
        .prop_map(|(r, small_area, thin_width, intersections, crease)| {
            (
                r,
                TagOptions {
                    small_area,
                    thin_width,
                    intersections,
                    crease,
                },
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(192))]

    #[test]
    fn fast_tags_equal_naive_on_random_meshes(m in mesh(), (r, opts) in options()) {
        let scene = build(&m);
        assert_same(&scene, r, &opts);
    }
}

#[test]
fn random_meshes_exercise_every_case() {
    // The generator reaches what the property is about: welds by key and by value, missing
    // neighbours, small polygons and interpenetration lines.
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut welded, mut lines, mut small, mut untagged) = (0, 0, 0, 0);
    for _ in 0..64 {
        let m = mesh().new_tree(&mut runner).unwrap().current();
        let scene = build(&m);
        let vertices: usize = scene.polygons.iter().map(|p| p.vertices.len()).sum();
        let tags = assert_same(&scene, 0.5, &TagOptions::DEFAULT);
        welded += vertices - Adjacency::build(&scene).welded_vertices;
        lines += tags.intersection_lines;
        small += tags.small_polygons;
        untagged += vertices - tags.tagged_edges;
    }
    assert!(welded > 0 && lines > 0 && small > 0 && untagged > 0);
}

#[test]
fn fast_tags_equal_naive_on_builtin_scenes() {
    for p in patterns::all() {
        let scene = screen(p.name, 96, 72);
        for r in [0.5, 1.5] {
            assert_same(&scene, r, &TagOptions::DEFAULT);
        }
    }
}

#[test]
fn fast_tags_equal_naive_on_the_benchmarks_at_full_size() {
    for (name, (w, h)) in [
        ("mesh-field", patterns::bench::FIELD_SIZE),
        ("layers-20k", patterns::bench::LAYERS_SIZE),
    ] {
        let scene = screen(name, w, h);
        assert_same(&scene, 0.5, &TagOptions::DEFAULT);
    }
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn tags_are_identical_for_1_2_and_4_threads() {
    let scenes = [
        screen("mesh-field", 640, 360),
        screen("layers-20k", 512, 512),
        screen("interpenetrating", 96, 77),
        screen("rounded-cube", 120, 110),
    ];
    for scene in &scenes {
        let run = |threads| {
            in_pool(threads, || {
                let adjacency = Adjacency::build(scene);
                let tags = Tags::build(scene, &adjacency, 0.5, &TagOptions::DEFAULT);
                (adjacency, tags)
            })
        };
        let one = run(1);
        assert_eq!(run(2), one);
        assert_eq!(run(4), one);
    }
}
