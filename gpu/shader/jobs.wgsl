// Twin of gpu/src/jobs.rs: the triangle (x) and the row within its bounding box (y) of job
// `job`, by binary search in the module's `job_starts` (starts per triangle, then the total).

fn job_count() -> u32 {
    return job_starts[arrayLength(&job_starts) - 1u];
}

fn find_job(job: u32) -> vec2<u32> {
    var lo = 0u;
    var hi = arrayLength(&job_starts) - 1u;
    while (hi - lo > 1u) {
        let mid = (lo + hi) / 2u;
        if (job_starts[mid] <= job) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return vec2<u32>(lo, job - job_starts[lo]);
}
