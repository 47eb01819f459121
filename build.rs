//! Embeds every module in spirv/ so the library needs no files at run time.
use std::fmt::Write as _;

fn main() {
    let dir = std::path::Path::new("spirv");
    println!("cargo:rerun-if-changed=spirv");
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.ends_with(".spv"))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    let mut out = String::from(
        "/// Every module in spirv/, by file stem.\npub static MODULES: &[(&str, &[u8])] = &[\n",
    );
    for n in &names {
        let stem = n.trim_end_matches(".spv");
        let path = std::fs::canonicalize(dir.join(n)).expect("spirv file path");
        println!("cargo:rerun-if-changed={}", path.display());
        writeln!(
            out,
            "    ({stem:?}, include_bytes!({:?})),",
            path.display().to_string()
        )
        .expect("write to string");
    }
    out.push_str("];\n");
    let dest =
        std::path::Path::new(&std::env::var("OUT_DIR").expect("OUT_DIR")).join("spirv_modules.rs");
    std::fs::write(dest, out).expect("write spirv_modules.rs");
}
