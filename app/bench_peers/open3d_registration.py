#!/usr/bin/env python3
"""Open3D registration as a peer in `tilam bench registration`.

Usage: open3d_registration.py TARGET SOURCE INIT.txt METHOD VOXEL_M MAX_CORR_M REPEATS
Prints one JSON object: {"method", "times_s": [...], "T_target_source": 4x4, "fitness", "inlier_rmse",
"num_source_points", "num_target_points", "version"}. Times cover voxel reduction, normals or covariances
and the ICP itself (file reading is not timed). METHOD: p2p | p2plane | gicp.
"""
import json
import sys
import time

import numpy as np
import open3d as o3d


def main(argv):
    if len(argv) != 8:
        sys.stderr.write(__doc__)
        return 2
    target_path, source_path, init_path, method, voxel, max_corr, repeats = argv[1:]
    voxel, max_corr, repeats = float(voxel), float(max_corr), int(repeats)
    target = o3d.io.read_point_cloud(target_path)
    source = o3d.io.read_point_cloud(source_path)
    if len(target.points) == 0 or len(source.points) == 0:
        sys.stderr.write(f"open3d could not read {target_path} or {source_path}\n")
        return 1
    init = np.loadtxt(init_path).reshape(4, 4)
    reg = o3d.pipelines.registration
    criteria = reg.ICPConvergenceCriteria(relative_fitness=1e-6, relative_rmse=1e-6, max_iteration=64)
    times, result, t, s = [], None, None, None
    for _ in range(repeats):
        start = time.perf_counter()
        t = target.voxel_down_sample(voxel) if voxel > 0 else target
        s = source.voxel_down_sample(voxel) if voxel > 0 else source
        if method == "p2p":
            estimation = reg.TransformationEstimationPointToPoint()
        else:
            search = o3d.geometry.KDTreeSearchParamHybrid(radius=max(voxel, 0.1) * 3.0, max_nn=20)
            t.estimate_normals(search)
            if method == "p2plane":
                estimation = reg.TransformationEstimationPointToPlane()
            else:
                s.estimate_normals(search)
                estimation = reg.TransformationEstimationForGeneralizedICP()
        if method == "gicp":
            result = reg.registration_generalized_icp(s, t, max_corr, init, estimation, criteria)
        else:
            result = reg.registration_icp(s, t, max_corr, init, estimation, criteria)
        times.append(time.perf_counter() - start)
    print(json.dumps({
        "method": "open3d-" + method,
        "times_s": times,
        "T_target_source": np.asarray(result.transformation).tolist(),
        "fitness": result.fitness,
        "inlier_rmse": result.inlier_rmse,
        "num_source_points": len(s.points),
        "num_target_points": len(t.points),
        "version": o3d.__version__,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
