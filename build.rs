//! Embeds every WGSL file of `shaders/` (`gpu::shader::SHADER_FILES`): the list is made from
//! the folder, so a new pass is its file and no line of Rust lists it. `shaders/bench/`, the
//! bench's own passes, only with the `bench` feature.

use std::path::Path;

fn wgsl_files(dir: &Path, prefix: &str, found: &mut Vec<String>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|error| panic!("cannot read {}: {error}", dir.display()))
        .map(|entry| entry.expect("a folder entry").path())
        .collect();
    entries.sort();
    for path in entries {
        let name = path
            .file_name()
            .and_then(|name| name.to_str())
            .expect("a UTF-8 file name");
        if path.is_dir() {
            wgsl_files(&path, &format!("{prefix}{name}/"), found);
        } else if name.ends_with(".wgsl") {
            found.push(format!("{prefix}{name}"));
        }
    }
}

fn main() {
    let shaders = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    println!("cargo:rerun-if-changed=shaders");
    let mut files = Vec::new();
    wgsl_files(&shaders, "", &mut files);
    let mut list = String::from("&[\n");
    for file in &files {
        if file.starts_with("bench/") {
            list.push_str("    #[cfg(feature = \"bench\")]\n");
        }
        list.push_str(&format!(
            "    ({file:?}, include_str!(concat!(env!(\"CARGO_MANIFEST_DIR\"), \"/shaders/{file}\"))),\n"
        ));
    }
    list.push_str("]\n");
    let out =
        Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("shader_files.rs");
    std::fs::write(&out, list).expect("the build script writes OUT_DIR");
}
