// Copies a rendered frame (row-major RGBA8, red in the low byte: the kernels' image) onto a
// window's surface texture, pixel for pixel from the top-left corner, black beyond it. The
// surface is written through a non-sRGB view, so each byte lands unchanged.

struct Size {
    width: u32,
    height: u32,
}

@group(0) @binding(0) var<uniform> size: Size;
@group(0) @binding(1) var<storage, read> image: array<u32>;

// One triangle that covers the whole target.
@vertex
fn cover(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let x = f32((i << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(i & 2u) * 2.0 - 1.0;
    return vec4<f32>(x, y, 0.0, 1.0);
}

@fragment
fn copy_pixel(@builtin(position) at: vec4<f32>) -> @location(0) vec4<f32> {
    // Fragment centres are at half pixels: truncation gives the pixel.
    let x = u32(at.x);
    let y = u32(at.y);
    if x >= size.width || y >= size.height {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    // v / 255 written to an 8-bit unorm target is v again.
    return unpack4x8unorm(image[y * size.width + x]);
}
