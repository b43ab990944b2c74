// mechlab renders: lit solids and translucent ghosts. Vertex colours and
// lighting are linear; the fragment shaders write sRGB-encoded values (the
// colour target is plain Rgba8Unorm, see COLOR_FORMAT in gpu.rs).

struct Globals {
    view_proj: mat4x4<f32>,
    // xyz: eye position (m); w: 1 for perspective, 0 for orthographic.
    eye: vec4<f32>,
    // xyz: unit view direction; w: ghost offset towards the camera (m).
    forward: vec4<f32>,
    // xyz: unit direction towards the key light; w: key intensity.
    key: vec4<f32>,
    // xyz: unit direction towards the fill light; w: fill intensity.
    fill: vec4<f32>,
    // x: ambient, y: specular strength, z: shininess (48: `shininess48`
    // computes the power by multiplications and assumes it).
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> g: Globals;

struct VsIn {
    @location(0) pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    // One colour per shape, so the same at a triangle's three vertices: not
    // interpolated (four fewer varyings per triangle and fragment on a CPU
    // rasteriser).
    @location(2) @interpolate(flat, either) color: vec4<f32>,
};

// The shadow blobs' vertex colour varies across a triangle (see fs_shadow).
struct ShadowOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

fn to_eye(world: vec3<f32>) -> vec3<f32> {
    if (g.eye.w > 0.5) {
        return normalize(g.eye.xyz - world);
    }
    return -g.forward.xyz;
}

@vertex
fn vs_solid(v: VsIn) -> VsOut {
    var o: VsOut;
    o.clip = g.view_proj * vec4<f32>(v.pos, 1.0);
    o.world = v.pos;
    o.normal = v.normal;
    o.color = v.color;
    return o;
}

@vertex
fn vs_shadow(v: VsIn) -> ShadowOut {
    var o: ShadowOut;
    o.clip = g.view_proj * vec4<f32>(v.pos, 1.0);
    o.color = v.color;
    return o;
}

@vertex
fn vs_ghost(v: VsIn) -> VsOut {
    var o: VsOut;
    let p = v.pos + to_eye(v.pos) * g.forward.w;
    o.clip = g.view_proj * vec4<f32>(p, 1.0);
    o.world = p;
    o.normal = v.normal;
    o.color = v.color;
    return o;
}

// x^48 by six multiplications (x^3, then four squarings): on a CPU
// rasteriser `pow` is an exp2/log2 pair of polynomials per lane, several
// times the cost.
fn shininess48(x: f32) -> f32 {
    let x3 = x * x * x;
    let x6 = x3 * x3;
    let x12 = x6 * x6;
    let x24 = x12 * x12;
    return x24 * x24;
}

fn shade(base: vec3<f32>, n: vec3<f32>, e: vec3<f32>) -> vec3<f32> {
    let dk = max(dot(n, g.key.xyz), 0.0);
    let df = max(dot(n, g.fill.xyz), 0.0);
    // Soft "hemisphere" ambient: slightly brighter for surfaces facing the camera.
    let amb = g.params.x * (0.75 + 0.25 * max(dot(n, e), 0.0));
    let h = normalize(g.key.xyz + e);
    let spec = g.params.y * shininess48(max(dot(n, h), 0.0)) * step(0.0, dot(n, g.key.xyz));
    return base * (amb + g.key.w * dk + g.fill.w * df) + vec3<f32>(spec);
}

// Linear → sRGB transfer function (IEC 61966-2-1), per channel.
fn encode_srgb(c: vec3<f32>) -> vec3<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    // x^(1/2.4) fitted by three square roots (x^1/2, x^1/4, x^1/8): within
    // 0.4/255 of the exact curve, cheaper than pow on a CPU rasteriser.
    let s1 = sqrt(x);
    let s2 = sqrt(s1);
    let s3 = sqrt(s2);
    let hi = 0.585122381 * s1 + 0.783140355 * s2 - 0.368262736 * s3;
    return select(hi, x * 12.92, x <= vec3<f32>(0.0031308));
}

@fragment
fn fs_solid(i: VsOut) -> @location(0) vec4<f32> {
    let n = normalize(i.normal);
    let e = to_eye(i.world);
    return vec4<f32>(encode_srgb(shade(i.color.rgb, n, e)), 1.0);
}

@fragment
fn fs_ghost(i: VsOut) -> @location(0) vec4<f32> {
    let n = normalize(i.normal);
    let e = to_eye(i.world);
    let ndv = clamp(abs(dot(n, e)), 0.0, 1.0);
    let r1 = 1.0 - ndv;
    let rim = r1 * r1 * r1;
    let lit = shade(i.color.rgb, n, e);
    let col = mix(lit, i.color.rgb * 0.35, rim);
    let a = mix(i.color.a, max(i.color.a, 0.8), rim);
    return vec4<f32>(encode_srgb(col), a);
}

// Ground-shadow blobs: colour.r is the falloff parameter (1 on the caster's
// axis, 0 on the rim), colour.a the blob's opacity. The pipeline blends
// dst * (1 - alpha): a multiplicative darkening of the floor.
@fragment
fn fs_shadow(i: ShadowOut) -> @location(0) vec4<f32> {
    // Flat over the inner 25 % of the half-width, smooth fall-off outside.
    let t = clamp(i.color.r / 0.75, 0.0, 1.0);
    return vec4<f32>(0.0, 0.0, 0.0, i.color.a * t * t * (3.0 - 2.0 * t));
}
