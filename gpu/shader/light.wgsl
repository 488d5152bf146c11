// Twin of reference/src/light.rs: Blinn-Phong reflection of a point light.

fn attenuation(k: i32, distance: i32) -> i32 {
    let x = mul_shr(k, distance, 20u);
    let x2 = mul_shr(x, x, 12u);
    return (ONE << 12u) / (ONE + x2);
}

struct LightRay {
    dir: vec3<i32>,
    distance: i32,
}

fn light_ray(light: KernelLight, p: vec3<i32>) -> LightRay {
    let to_light = light.position - p;
    return LightRay(normalize3(to_light), length3(to_light));
}

fn reflected_light(
    light: KernelLight,
    ray: LightRay,
    m: KernelMaterial,
    n: vec3<i32>,
    e: vec3<i32>,
    diffuse_weight: i32,
    attenuation_k: i32,
) -> vec3<i32> {
    let ndl = max(dot12(n, ray.dir), 0);
    let h = normalize3(ray.dir + e);
    let ndh = max(dot12(n, h), 0);
    var spec = 0;
    if (ndl > 0) {
        spec = pow12(ndh, m.specular_exponent);
    }
    let diffuse = mul12(diffuse_weight, ndl);
    let atten = attenuation(attenuation_k, ray.distance);
    var out = vec3<i32>(0);
    for (var c = 0u; c < 3u; c++) {
        let reflectance = mul12(m.diffuse[c], diffuse) + mul12(m.specular[c], spec);
        let incoming = mul12(light.color[c], atten);
        out[c] = mul_shr(incoming, reflectance, 12u);
    }
    return out;
}
