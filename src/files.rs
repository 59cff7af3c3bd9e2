//! Writing files whole or not at all: every output goes to a temporary file beside its target
//! and is renamed over it, so an interrupted write never leaves a partial file. And the small
//! formats more than one room reads or writes: PNG, the FNV-1a checksum, CSV fields.

use std::io::Write;
use std::path::Path;

/// Environment variable: milliseconds to wait between writing a temporary file and renaming it,
/// so a test can interrupt an export at a known point (`tests/suite/hard_cases_files.rs`). Unset or
/// unparsable: no wait.
pub const WRITE_PAUSE_ENV: &str = "SKYLUT_TEST_WRITE_PAUSE_MS";

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let folder = path
        .parent()
        .filter(|parent| !parent.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{} is not a file path", path.display()),
        )
    })?;
    let temporary = folder.join(format!(
        ".{}.{}.partial",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut file = std::fs::File::create(&temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        if let Some(pause_ms) = std::env::var(WRITE_PAUSE_ENV)
            .ok()
            .and_then(|text| text.parse::<u64>().ok())
        {
            std::thread::sleep(std::time::Duration::from_millis(pause_ms));
        }
        std::fs::rename(&temporary, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result
}

/// The channels of the 8-bit pixels [`png_bytes`] encodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PngChannels {
    /// Three bytes a pixel.
    Rgb,
    /// Four bytes a pixel.
    Rgba,
}

/// PNG bytes of `width` × `height` 8-bit pixels, rows from the top, channels interleaved.
pub fn png_bytes(
    width: u32,
    height: u32,
    channels: PngChannels,
    pixels: &[u8],
) -> anyhow::Result<Vec<u8>> {
    let per_pixel = match channels {
        PngChannels::Rgb => 3,
        PngChannels::Rgba => 4,
    };
    anyhow::ensure!(
        pixels.len() == width as usize * height as usize * per_pixel,
        "{} bytes of pixels for a {width} × {height} image of {per_pixel} channels",
        pixels.len()
    );
    let color = match channels {
        PngChannels::Rgb => image::ExtendedColorType::Rgb8,
        PngChannels::Rgba => image::ExtendedColorType::Rgba8,
    };
    let mut bytes = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut bytes),
        pixels,
        width,
        height,
        color,
    )?;
    Ok(bytes)
}

/// An image file's pixels as 8-bit RGBA, rows from the top: (width, height, pixels). Any
/// colour type and depth the PNG codec reads (16-bit channels rounded to 8).
pub fn read_rgba8(bytes: &[u8]) -> anyhow::Result<(u32, u32, Vec<u8>)> {
    let decoded = image::load_from_memory(bytes)?.into_rgba8();
    Ok((decoded.width(), decoded.height(), decoded.into_raw()))
}

/// An image file's first channel at full depth, scaled to [0, 1], rows from the top: (width,
/// height, values). A 16-bit greyscale PNG keeps its 65,536 levels (a heightmap's).
pub fn read_luminance(bytes: &[u8]) -> anyhow::Result<(u32, u32, Vec<f32>)> {
    let decoded = image::load_from_memory(bytes)?.into_luma16();
    let values = decoded
        .as_raw()
        .iter()
        .map(|&level| f32::from(level) / f32::from(u16::MAX))
        .collect();
    Ok((decoded.width(), decoded.height(), values))
}

/// FNV-1a, 64 bits: a stable hash (across runs, versions and machines, unlike `DefaultHasher`)
/// for cache keys and the checksums of exported files. Not cryptographic.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325u64, |hash, &byte| {
        (hash ^ byte as u64).wrapping_mul(0x100000001b3)
    })
}

/// One field after another of a CSV line as the bench writes them: commas inside double quotes
/// belong to their field, and the quotes are dropped.
pub fn csv_fields(line: &str) -> Vec<String> {
    let mut fields = vec![String::new()];
    let mut quoted = false;
    for character in line.chars() {
        match character {
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(String::new()),
            other => fields.last_mut().expect("one field at least").push(other),
        }
    }
    fields
}
