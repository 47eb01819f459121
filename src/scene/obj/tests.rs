use super::*;
use proptest::prelude::*;

const PATH: &str = "test.obj";

fn load_bytes(bytes: &[u8], options: ObjOptions) -> Result<Scene> {
    from_bytes(Path::new(PATH), bytes, options)
}

const SAMPLE: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvn 0 0 1\n\
                      f 1/1/1 2/2/1 3/1/1 4/2/1\nf -4 -3 -2\nl 1 2 3\n";

#[test]
fn index_rules() {
    let k = ("vertex", "vertices");
    assert!(
        check_index("1", k, 3, 0).is_ok(),
        "forward references resolve at the end"
    );
    assert!(check_index("3", k, 3, 3).is_ok());
    assert!(check_index("4", k, 3, 3).is_err());
    assert!(check_index("0", k, 3, 3).is_err());
    assert!(check_index("-3", k, 3, 3).is_ok());
    assert!(check_index("-3", k, 3, 2).is_err());
    assert!(check_index("nonsense", k, 3, 3).is_ok(), "left to tobj");
    assert!(check_index("18446744073709551616", k, 3, 3).is_err());
}

#[test]
fn degenerate_is_relative_to_size() {
    assert!(is_degenerate([0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]));
    assert!(is_degenerate([0.0; 3], [0.0; 3], [1.0, 1.0, 0.0]));
    assert!(!is_degenerate([0.0; 3], [1e-6, 0.0, 0.0], [0.0, 1e-6, 0.0]));
    assert!(!is_degenerate(
        [1e30, 0.0, 0.0],
        [0.0, 1e30, 0.0],
        [0.0, 0.0, 1e30]
    ));
    assert!(is_degenerate([0.0; 3], [1.0, 0.0, 0.0], [0.5, 1e-9, 0.0]));
}

#[test]
fn only_geometry_reaches_tobj() {
    let checked = precheck(Path::new(PATH), SAMPLE).unwrap();
    assert_eq!(checked.faces, 2);
    assert!(!checked.all_normals);
    assert!(checked
        .text
        .lines()
        .all(|l| l.starts_with("v ") || l.starts_with("vn ") || l.starts_with("f ")));
    let scene = load_bytes(SAMPLE.as_bytes(), ObjOptions::default()).unwrap();
    // The quad's two triangles and the relative-index triangle; the `l`
    // line is not a face.
    assert_eq!(scene.parts[0].triangles.len(), 3);
}

#[test]
fn partial_vertex_colours_are_ignored() {
    let text = "v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0 0 0 1\nf 1 2 3\n";
    let scene = load_bytes(text.as_bytes(), ObjOptions::default()).unwrap();
    assert_eq!(scene.parts[0].triangles.len(), 1);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// Cut anywhere and with bytes overwritten, a file gives a scene or
    /// an error, never a panic.
    #[test]
    fn mangled_files_never_panic(
        cut in 0..=SAMPLE.len(),
        edits in prop::collection::vec((0..SAMPLE.len(), prop::sample::select(
            b"-0123456789/ .enaif\nv\xff".to_vec())), 0..6),
        as_is in any::<bool>(),
    ) {
        let mut bytes = SAMPLE.as_bytes().to_vec();
        for (at, byte) in edits {
            bytes[at] = byte;
        }
        bytes.truncate(cut);
        let options = ObjOptions { as_is, up: UpAxis::Y };
        if let Ok(scene) = load_bytes(&bytes, options) {
            prop_assert!(scene.mesh.triangle_count() > 0);
        }
    }
}
