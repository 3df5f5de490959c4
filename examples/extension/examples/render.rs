//! Renders the demo scene of `strahl-extension` to a PNG: `cargo run --release -p
//! strahl-extension --example render -- demo.png [f32|f64|fixed] [width height]`.

use strahl_extension::{render, Number};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = args.first().map_or("demo.png", String::as_str);
    let precision = args.get(1).map_or("f32", String::as_str);
    let size = |i: usize, d: u32| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let (w, h) = (size(2, 640), size(3, 480));
    let number = match precision {
        "f64" => Number::F64,
        "fixed" => Number::Fixed,
        _ => Number::F32,
    };
    let mut pixels = vec![0u8; (w as usize) * (h as usize) * 4];
    render(number, &mut pixels, w, h)?;
    strahl_host::png::write_rgba(out.as_ref(), w, h, &pixels)?;
    Ok(())
}
