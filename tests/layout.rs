//! The WGSL program validates with naga, and every struct shared with Rust
//! has the same size and member offsets on both sides. No device needed.

use glint::gpu::shader;
use glint::shared::records::struct_layouts;

#[test]
fn shader_program_validates_with_naga() {
    if let Err(e) = shader::validate() {
        panic!("the joined WGSL does not validate:\n{e}");
    }
    let (module, _) = shader::validate().unwrap();
    assert!(
        module.entry_points.iter().any(|e| e.name == shader::ENTRY_POINT),
        "entry point {} missing",
        shader::ENTRY_POINT
    );
}

#[test]
fn every_shader_file_is_joined() {
    // A .wgsl file in shaders/ that is not in shader_files() would be dead code
    fn walk(dir: &std::path::Path, root: &std::path::Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, root, out);
            } else if p.extension().is_some_and(|x| x == "wgsl") {
                out.push(p.strip_prefix(root).unwrap().to_string_lossy().replace('\\', "/"));
            }
        }
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut files = Vec::new();
    walk(&root, &root, &mut files);
    // The viewer's display and accumulation passes are programs of their own
    // (validated by the viewer's tests); templates/ holds the pieces the
    // generator fills (src/gpu/shader.rs checks that each is embedded)
    files.retain(|f| !f.starts_with("viewer/") && !f.starts_with("templates/"));
    files.sort();
    let mut joined: Vec<String> = shader::shader_files().iter().map(|(n, _)| n.to_string()).collect();
    joined.sort();
    assert_eq!(files, joined);
}

#[test]
fn rust_and_wgsl_structs_have_identical_layouts() {
    let (module, _) = shader::validate().expect("valid WGSL");
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).expect("layout");
    for rust in struct_layouts() {
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(rust.name))
            .unwrap_or_else(|| panic!("WGSL has no struct {}", rust.name));
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            panic!("{} is not a struct in WGSL", rust.name);
        };
        assert_eq!(layouter[handle].size, *span);
        assert_eq!(*span as usize, rust.size, "size of {}", rust.name);
        let wgsl: Vec<(&str, usize)> =
            members.iter().map(|m| (m.name.as_deref().unwrap_or("?"), m.offset as usize)).collect();
        assert_eq!(wgsl, rust.members, "members and offsets of {}", rust.name);
    }
}

#[test]
fn prelude_constants_round_trip() {
    // Each f32 constant must parse back to the exact Rust value
    let prelude = shader::prelude();
    for (name, value) in
        [("T_FAR", glint::math::T_FAR), ("NO_HIT", glint::math::NO_HIT), ("OFFSET_SCALE", glint::math::OFFSET_SCALE)]
    {
        let line = prelude.lines().find(|l| l.starts_with(&format!("const {name}:"))).unwrap();
        let literal = line.rsplit('=').next().unwrap().trim().trim_end_matches(';');
        assert_eq!(literal.parse::<f32>().unwrap(), value, "{name}");
    }
}
