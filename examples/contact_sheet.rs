//! Lays the TGA/PNG images of a folder out in a grid (sorted by name) as one PNG:
//! `cargo run --release --example contact_sheet -- out/assignment4 docs/seed-renders.png 9`

use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let (Some(dir), Some(out)) = (args.next(), args.next()) else {
        anyhow::bail!("usage: contact_sheet DIR OUT.png [COLUMNS]");
    };
    let columns: usize = args.next().map(|c| c.parse()).transpose()?.unwrap_or(9);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "tga" || e == "png"))
        .collect();
    files.sort();
    anyhow::ensure!(!files.is_empty(), "no TGA or PNG images in {dir}");
    let images = files.iter().map(|f| imgtool::load(f)).collect::<Result<Vec<_>, _>>()?;
    let (w, h) = (images[0].width, images[0].height);
    const GAP: usize = 4;
    let rows = images.len().div_ceil(columns);
    let (sheet_w, sheet_h) = (columns * (w + GAP) + GAP, rows * (h + GAP) + GAP);
    let mut rgb = vec![255u8; sheet_w * sheet_h * 3];
    for (i, image) in images.iter().enumerate() {
        anyhow::ensure!((image.width, image.height) == (w, h), "{} has another size", files[i].display());
        let (x0, y0) = (GAP + (i % columns) * (w + GAP), GAP + (i / columns) * (h + GAP));
        let channels: Vec<&[f32]> = ["R", "G", "B"].iter().map(|c| image.channel(c).unwrap_or(&[])).collect();
        anyhow::ensure!(channels.iter().all(|c| c.len() == w * h), "{} is not RGB", files[i].display());
        for y in 0..h {
            for x in 0..w {
                let at = ((y0 + y) * sheet_w + x0 + x) * 3;
                for c in 0..3 {
                    rgb[at + c] = (channels[c][y * w + x] * 255.0).round() as u8;
                }
            }
        }
    }
    imgtool::write_png(out.as_ref(), sheet_w, sheet_h, &rgb)?;
    println!("{out}: {} images, {columns} per row", images.len());
    Ok(())
}
