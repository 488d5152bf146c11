// Twin of reference/src/light.rs: point lights, their falloff and Blinn-Phong reflection.

fn attenuation(k: i32, distance: i32) -> i32 {
    let x = mul_shr(k, distance, 20u);
    let x2 = mul_shr(x, x, 12u);
    return (ONE << 12u) / (ONE + x2);
}

fn inverse_square(c: i32, distance: i32) -> i32 {
    let d = u32(max(distance, ONE));
    let b = bit_length(d);
    var m = d << (16u - min(b, 16u));
    if (b >= 16u) {
        m = d >> (b - 16u);
    }
    let q = ((0x80000000u / m) << 15u) / m;
    let s = 2u * b - 10u;
    let first = min(s, 31u);
    return mul_shr(c, i32(q), first) >> (s - first);
}

struct LightRay {
    dir: vec3<i32>,
    distance: i32,
}

fn light_ray(light: KernelLight, p: vec3<i32>) -> LightRay {
    let to_light = light.position - p;
    return LightRay(normalize3(to_light), length3(to_light));
}

fn incoming(light: KernelLight, ray: LightRay) -> vec3<i32> {
    var out = vec3<i32>(0);
    if (has_flag(FLAG_INVERSE_SQUARE)) {
        for (var c = 0u; c < 3u; c++) {
            out[c] = min(inverse_square(light.color[c], ray.distance), MAX_INCOMING);
        }
    } else {
        let atten = attenuation(params.attenuation_k, ray.distance);
        for (var c = 0u; c < 3u; c++) {
            out[c] = mul12(light.color[c], atten);
        }
    }
    return out;
}

fn reflectance(m: KernelMaterial, n: vec3<i32>, l: vec3<i32>, e: vec3<i32>, diffuse_weight: i32) -> vec3<i32> {
    let ndl = max(dot12(n, l), 0);
    if (ndl == 0) {
        return vec3<i32>(0);
    }
    let h = normalize3(l + e);
    var lobe = pow12(max(dot12(n, h), 0), m.specular_exponent);
    if (has_flag(FLAG_INVERSE_SQUARE)) {
        lobe = mul12(mul12(lobe, m.specular_norm), ndl);
    }
    let diffuse = mul12(diffuse_weight, ndl);
    var out = vec3<i32>(0);
    for (var c = 0u; c < 3u; c++) {
        out[c] = mul12(m.diffuse[c], diffuse) + mul12(m.specular[c], lobe);
    }
    return out;
}

fn voxel_reflectance(m: KernelMaterial, n: vec3<i32>, l: vec3<i32>) -> vec3<i32> {
    if (!has_flag(FLAG_INVERSE_SQUARE)) {
        return reflectance(m, n, l, n, ONE);
    }
    let ndl = max(dot12(n, l), 0);
    var out = vec3<i32>(0);
    for (var c = 0u; c < 3u; c++) {
        out[c] = mul12(m.voxel_albedo[c], ndl);
    }
    return out;
}

fn voxel_albedo(m: KernelMaterial) -> vec3<i32> {
    if (has_flag(FLAG_INVERSE_SQUARE)) {
        return m.voxel_albedo;
    }
    return m.diffuse;
}

fn reflected(incoming: vec3<i32>, reflectance: vec3<i32>) -> vec3<i32> {
    var out = vec3<i32>(0);
    for (var c = 0u; c < 3u; c++) {
        out[c] = mul_shr(incoming[c], reflectance[c], 12u);
    }
    return out;
}
