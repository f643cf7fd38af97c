"""Benchmark of the annotation chain at the thesis' scale: decimate -> register -> transfer.

The thesis registered a 5 million point synthetic cloud onto a 54 million point scan
(Table 5.2). This script builds a street of that size programmatically
(:mod:`hdgis.annotate.scene`; nothing is read or committed), misregisters the scan by
1.5 m / 1 deg, and prints wall time and peak memory per stage, the registration error
against the known transform, and the label scores. When Open3D is importable it also times
Open3D's point-to-plane ICP with the same coarse-to-fine schedule on the same inputs and
prints the time ratio.

Goal (issue 4): <= 3 min and <= 8 GB on 2 cores at full scale.

    python bench/annotate_bench.py              # full scale: 54 M + 5 M points
    python bench/annotate_bench.py --scale 0.1  # 5.4 M + 0.5 M points
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc
from contextlib import contextmanager
from pathlib import Path

import numpy as np

FULL_SCAN, FULL_SYNTH = 54_350_752, 5_123_424  # thesis Table 5.2 (uniform sampling)
#: Points per metre of street per unit density (measured on street_scene).
SCAN_PER_M_DENSITY, SYNTH_PER_M_DENSITY = 39.5, 104.0


def rss_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2 ** 20


@contextmanager
def stage(name: str, table: list):
    tracemalloc.reset_peak()
    started = time.perf_counter()
    yield
    seconds = time.perf_counter() - started
    peak = tracemalloc.get_traced_memory()[1] / 2 ** 30
    table.append((name, seconds, peak, rss_gb()))
    print(f"{name:<12} {seconds:8.1f} s   peak traced {peak:6.2f} GB   max RSS {rss_gb():6.2f} GB",
          flush=True)


def open3d_icp(source: np.ndarray, target: np.ndarray, schedule, init: np.ndarray,
               radius: float, max_nn: int) -> tuple[np.ndarray, float]:
    """Open3D point-to-plane ICP over the same schedule (voxel, gate, iterations)."""
    import open3d as o3d

    reg = o3d.pipelines.registration
    transform = init.copy()
    started = time.perf_counter()
    src_all = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(source))
    tgt_all = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(target))
    for s in schedule:
        src = src_all.voxel_down_sample(s.voxel)
        tgt = tgt_all.voxel_down_sample(s.voxel)
        tgt.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=max(radius, 2 * s.voxel),
                                                                  max_nn=max_nn))
        out = reg.registration_icp(src, tgt, s.max_distance, transform,
                                   reg.TransformationEstimationPointToPlane(),
                                   reg.ICPConvergenceCriteria(max_iteration=s.max_iterations))
        transform = np.asarray(out.transformation)
    return transform, time.perf_counter() - started


def street_settings(scale: float) -> tuple[float, float, float]:
    """Street length (m), scan and synthetic densities (points/m²) of a bench scale."""
    length = max(60.0, 500.0 * scale)
    return (length, FULL_SCAN * scale / (SCAN_PER_M_DENSITY * length),
            FULL_SYNTH * scale / (SYNTH_PER_M_DENSITY * length))


def generate_inputs(folder: Path, scale: float, seed: int) -> int:
    """Simulate the scan and sample the synthetic cloud; save them as .npy in ``folder``."""
    from hdgis.annotate.scene import rigid_transform, sample_synthetic, simulate_scan, street_scene

    length, scan_density, synth_density = street_settings(scale)
    scene = street_scene(length=length, seed=seed)
    truth_t = rigid_transform(1.0, (1.2, -0.9, 0.3), centre=scene.origin + [length / 2, 0, 0])
    scan = simulate_scan(scene, density=scan_density, noise=0.02, transform=truth_t, seed=seed + 1)
    np.save(folder / "scan_xyz.npy", scan.xyz)
    for name in ("truth", "intensity"):
        np.save(folder / f"scan_{name}.npy", scan.dims[name])
    del scan
    synthetic = sample_synthetic(scene, density=synth_density, seed=seed + 2)
    np.save(folder / "synthetic_xyz.npy", synthetic.xyz)
    for name, values in synthetic.dims.items():
        np.save(folder / f"synthetic_{name}.npy", values)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scale", type=float, default=1.0, help="fraction of the thesis' point counts")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-open3d", action="store_true", help="skip the Open3D comparison")
    parser.add_argument("--generate-into", type=Path, help=argparse.SUPPRESS)  # the child's job
    args = parser.parse_args(argv)
    if args.generate_into:
        return generate_inputs(args.generate_into, args.scale, args.seed)

    from hdgis.annotate.scene import rigid_transform, street_scene
    from hdgis.evaluate import evaluate
    from hdgis.lasio import PointCloud
    from hdgis.register import (RegistrationConfig, apply_transform, register,
                                rotation_angle_deg, voxel_decimate)
    from hdgis.transfer import TransferConfig, transfer_labels

    length, scan_density, synth_density = street_settings(args.scale)
    print(f"hdgis annotate bench: scale {args.scale:g}, street {length:.0f} m, "
          f"scan {scan_density:.0f} pts/m², synthetic {synth_density:.0f} pts/m², "
          f"{os.cpu_count()} CPUs", flush=True)
    t0 = time.perf_counter()
    scene = street_scene(length=length, seed=args.seed)
    truth_t = rigid_transform(1.0, (1.2, -0.9, 0.3), centre=scene.origin + [length / 2, 0, 0])
    with tempfile.TemporaryDirectory(prefix="hdgis-bench-") as folder:
        # The clouds are made in a child process and loaded here, as a user loads LAS
        # files: simulating 54 M points peaks far above what the pipeline needs, and that
        # peak must not count in the pipeline's max RSS.
        subprocess.run([sys.executable, __file__, "--generate-into", folder, "--scale", str(args.scale),
                        "--seed", str(args.seed)], check=True)
        scan = PointCloud(np.load(Path(folder, "scan_xyz.npy")),
                          {name: np.load(Path(folder, f"scan_{name}.npy")) for name in ("truth", "intensity")},
                          scene.crs)
        synthetic = PointCloud(np.load(Path(folder, "synthetic_xyz.npy")),
                               {p.stem.removeprefix("synthetic_"): np.load(p)
                                for p in Path(folder).glob("synthetic_*.npy") if p.stem != "synthetic_xyz"},
                               scene.crs)
    print(f"generated {len(scan):,} scan points and {len(synthetic):,} synthetic points "
          f"in {time.perf_counter() - t0:.1f} s (a child process; not part of the timings); "
          f"max RSS {rss_gb():.2f} GB with them loaded", flush=True)

    config = RegistrationConfig()
    tracemalloc.start()
    table: list = []
    total = time.perf_counter()
    with stage("decimate", table):
        keep = voxel_decimate(scan.xyz, config.stages[-1].voxel)
        decimated = PointCloud(scan.xyz[keep], {k: v[keep] for k, v in scan.dims.items()
                                                if k == "intensity"}, scan.crs)
    with stage("register", table):
        result = register(synthetic, decimated, config)
    with stage("transfer", table):
        labelled = transfer_labels(scan, synthetic, scene.layers,
                                   TransferConfig(transform=tuple(map(tuple, result.transform.tolist()))))
    total = time.perf_counter() - total
    tracemalloc.stop()
    print(f"{'total':<12} {total:8.1f} s   max RSS {rss_gb():6.2f} GB   "
          f"(goal <= 180 s, <= 8 GB on 2 cores)")
    print(f"decimated scan: {len(decimated):,} points; registration: {result.summary()}")
    corners = scene.origin + np.array([[x, y, z] for x in (0, length) for y in (-18, 20) for z in (0, 15)])
    error = np.linalg.inv(truth_t) @ result.transform
    print(f"registration error: {np.abs(apply_transform(corners, error) - corners).max() * 1000:.1f} mm "
          f"(largest over the scene), {rotation_angle_deg(error):.5f} deg")
    truth = scan.dims["truth"]
    mapped = sorted(set(np.unique(truth).tolist()) - {-1})
    report = evaluate(truth, labelled.dims["class_id"], score_labels=mapped)
    clutter = truth == -1
    print(f"labels: overall accuracy {report.accuracy:.4f}, mIoU {report.miou:.4f} (mapped classes), "
          f"unknown kept on clutter {np.mean(labelled.dims['class_id'][clutter] == -1):.4f}")

    if not args.no_open3d:
        try:
            import open3d  # noqa: F401
        except ImportError:
            print("open3d not importable: no comparison (pip install open3d-cpu)")
            return 0
        ours = table[1][1]
        from hdgis.catalog import load_catalog

        keep_src = ~np.isin(synthetic.dims["class_id"], load_catalog().class_ids(config.exclude_classes))
        transform, seconds = open3d_icp(synthetic.xyz[keep_src] - scene.origin,
                                        decimated.xyz - scene.origin, config.stages,
                                        _centred(truth_t @ np.linalg.inv(truth_t), scene.origin),
                                        config.normal_radius, config.normal_max_nn)
        shift = np.eye(4)
        shift[:3, 3] = scene.origin
        o3d_world = shift @ transform @ np.linalg.inv(shift)
        o3d_error = np.linalg.inv(truth_t) @ o3d_world
        print(f"open3d point-to-plane ICP, same schedule and inputs: {seconds:.1f} s "
              f"(ours {ours:.1f} s: Open3D / ours = {seconds / ours:.2f}); its error "
              f"{np.abs(apply_transform(corners, o3d_error) - corners).max() * 1000:.1f} mm, "
              f"{rotation_angle_deg(o3d_error):.5f} deg")
    return 0


def _centred(matrix: np.ndarray, origin: np.ndarray) -> np.ndarray:
    shift = np.eye(4)
    shift[:3, 3] = origin
    return np.linalg.inv(shift) @ matrix @ shift


if __name__ == "__main__":
    sys.exit(main())
