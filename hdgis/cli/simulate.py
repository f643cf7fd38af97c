"""``hdgis simulate MAP -o SCAN.laz``: a simulated mobile-mapping scan with known truth."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import click

from hdgis.cli._options import NumberList, classes_option, config_option, limited, output_option, overwrite_option
from hdgis.errors import InputError

log = logging.getLogger("hdgis.simulate")
#: Where the ranges of the settings live (imported when an option is parsed, not for --help).
LIMITS = "hdgis.simulate.config"
INTENSITY_LIMITS = "hdgis.simulate.intensity"
#: The intensity options: each overrides its setting of --intensity-model's preset.
INTENSITY_OPTIONS = ("range_decay", "incidence", "channel_gain", "speckle", "worn_fraction", "worn_contrast",
                     "unpainted_marks", "saturation")


@click.command("simulate")
@click.argument("map_path", metavar="MAP.xodr|MAP.gpkg", type=click.Path(dir_okay=False, path_type=Path))
@output_option("Scan to write (.laz or .las); SCAN.transform.json is written beside it.")
@click.option("--speed", type=limited(LIMITS, "speed"), default=None, help="Vehicle speed, m/s (default 12).")
@click.option("--rate", "rotation_rate", type=limited(LIMITS, "rotation_rate"), default=None,
              help="Scanner revolutions per second (default 10).")
@click.option("--beams", type=limited(LIMITS, "beams", int), default=None,
              help="Laser channels (default 32).")
@click.option("--fov", type=NumberList(float, 2), default=None, metavar="LOW,HIGH",
              help="Vertical field of view, degrees (default -25,15).")
@click.option("--h-res", "horizontal_resolution", type=limited(LIMITS, "horizontal_resolution"), default=None,
              help="Azimuth step between firings, degrees (default 2.0; real sensors 0.1-0.4).")
@click.option("--range", "max_range", type=limited(LIMITS, "max_range"), default=None,
              help="Maximum range, m (default 80).")
@click.option("--noise", "range_noise", type=limited(LIMITS, "range_noise"), default=None,
              help="Range noise sigma, m (default 0.02).")
@click.option("--spacing", "trajectory_spacing", type=limited(LIMITS, "trajectory_spacing"), default=None,
              help="Trajectory resampling step, m (default 0.5).")
@click.option("--lanes", type=click.Choice(["outer", "right", "all"]), default=None,
              help="Driving lanes to drive: outermost of each direction (default), one direction, or all.")
@click.option("--max-length", type=limited(LIMITS, "max_length"), default=None,
              help="Stop after driving this many metres.")
@click.option("--clutter", "clutter_density", type=limited(LIMITS, "clutter_density"), default=None,
              help="Amount of unmapped clutter (cars, people, bushes, furniture): 1 = default, 0 = none.")
@click.option("--map-error", type=limited(LIMITS, "map_error"), default=None,
              help="Largest offset of façades, poles, trees and signs from the map, m (default 0.2).")
@click.option("--misregistration", type=NumberList(float, 2, zero_alone=True),
              default=None, metavar="METRES,DEGREES",
              help="Georeferencing error applied to the scan (default 1.5,1.0); 0 for none.")
@click.option("--intensity-bits", type=limited(LIMITS, "intensity_bits", int), default=None,
              help="Intensity resolution, 8-16 bits, scaled to 16-bit LAS (default 16; 8 like a Velodyne).")
@click.option("--intensity-model", type=click.Choice(["basic", "realistic"]), default="basic", show_default=True,
              help="Intensity preset: basic (mild fall-off, all marks painted) or realistic (40 m range decay, "
                   "incidence fall-off, +-30 % channel gains, 20 % speckle, 20 % worn paint, kerb marks unpainted, "
                   "saturation). The options below override single settings.")
@click.option("--range-decay", type=limited(INTENSITY_LIMITS, "range_decay"), default=None,
              help="Range over which intensity falls by e, m (basic 250, realistic 40).")
@click.option("--incidence-falloff", "incidence", type=limited(INTENSITY_LIMITS, "incidence"), default=None,
              help="Weight of the incidence fall-off, 0 none .. 1 Lambertian (basic 0.75, realistic 0.9).")
@click.option("--channel-gain", type=limited(INTENSITY_LIMITS, "channel_gain"), default=None,
              help="Spread of the laser channels' gains, +- fraction (basic 0, realistic 0.3).")
@click.option("--speckle", type=limited(INTENSITY_LIMITS, "speckle"), default=None,
              help="Echo-to-echo spread of log intensity (basic 0.15, realistic 0.2).")
@click.option("--worn-paint", "worn_fraction", type=limited(INTENSITY_LIMITS, "worn_fraction"), default=None,
              help="Share of the paint that is worn (basic 0, realistic 0.2).")
@click.option("--worn-contrast", type=limited(INTENSITY_LIMITS, "worn_contrast"), default=None,
              help="Share of paint's extra brightness over asphalt that worn paint keeps (default 0.2).")
@click.option("--unpainted-marks/--painted-marks", default=None,
              help="Marks the catalog says are no paint (curb) reflect as concrete (realistic) or as paint (basic).")
@click.option("--saturation", type=limited(INTENSITY_LIMITS, "saturation"), default=None,
              help="Receiver saturation, fraction of the 16-bit range (basic 1, realistic 0.6).")
@click.option("--point-order", type=click.Choice(["time", "frame"]), default=None,
              help="Firing order (default), or each revolution ring by ring (smaller LAZ).")
@click.option("--no-second-returns", is_flag=True, help="Record first returns only.")
@click.option("--seed", type=limited(LIMITS, "seed", int), default=None,
              help="Random seed (default 0); same seed, same scan.")
@click.option("--workers", type=limited(LIMITS, "workers", int), default=None,
              help="Processes casting rays (default 1); the scan does not depend on it.")
@classes_option("classes_path")
@overwrite_option()
@config_option()
def simulate(map_path: Path, output: Path, fov: tuple[float, float] | None,
             misregistration: tuple[float, float] | None,
             no_second_returns: bool, classes_path: Path | None, overwrite: bool, intensity_model: str,
             **options) -> None:
    """Simulate a mobile-mapping LiDAR survey of MAP and write it to the -o scan.

    The map is made real first (rough roads, curbs, terrain, real tree crowns,
    façades and poles off the map by up to --map-error, parked cars, people...),
    then a spinning multi-beam scanner is driven along the driving lanes and the
    echoes are ray-cast with Embree. Each point carries its true class in the
    extra dimension `truth` (-1 for unmapped clutter and terrain) and the ASPRS
    code of it in Classification. The whole scan is then displaced by a known
    rigid error, written to SCAN.transform.json:
    points_scan = matrix @ points_true.
    """
    from hdgis._atomic import check_outputs
    from hdgis._extras import require_extra
    from hdgis.catalog import load_catalog
    from hdgis.cli._config import config_input, resolved_config_path, write_resolved_config
    from hdgis.simulate import SimulationConfig, run_simulation, write_scan
    from hdgis.simulate.georef import transform_path
    from hdgis.simulate.intensity import intensity_model as preset

    require_extra("simulate", "simulate")
    resolved = resolved_config_path(output)
    check_outputs([output, transform_path(output), resolved], overwrite,
                  inputs=[map_path, classes_path, config_input()])
    if output.suffix.lower() not in (".las", ".laz"):
        raise InputError(f"{output}: the scan must be written as .las or .laz")
    settings = {k: v for k, v in options.items() if v is not None and k not in INTENSITY_OPTIONS}
    settings["intensity"] = preset(intensity_model, **{k: options[k] for k in INTENSITY_OPTIONS
                                                       if options.get(k) is not None})
    if fov is not None:
        settings["fov"] = fov
    if misregistration is not None:
        settings["misregistration"] = misregistration
    if no_second_returns:
        settings["second_return_probability"] = 0.0
    config = SimulationConfig(**settings)
    catalog = load_catalog(classes_path)
    start = time.perf_counter()
    sim = run_simulation(map_path, config, catalog)
    laz, sidecar = write_scan(output, sim, catalog, overwrite=overwrite)
    write_resolved_config(resolved, overwrite)
    driven = sum(p.length for p in sim.passes)
    elapsed = time.perf_counter() - start
    click.echo(f"{laz}: {len(sim.cloud):,} points from {sim.rays:,} beams, {len(sim.passes)} pass(es), "
               f"{driven:.0f} m driven, {len(sim.world):,} triangles, {elapsed:.1f} s")
    click.echo(f"{sidecar}: translation {', '.join(f'{v:.3f}' for v in sim.transform_info['translation'])} m, "
               f"yaw {sim.transform_info['rotation_deg']['yaw']:.3f} deg")
