"""
An OpenDRIVE road, followed in its right lane
=============================================

OpenDRIVE's plan view is made of the toolbox's own pieces. Here the
``scenariogeneration`` package writes a road (a line, a spiral into a
120 m arc, a spiral into a 150 m reverse bend, a spiral out, a line), and
``opendrive.read`` imports the centre line of its right lane (lane -1,
1.75 m right of the reference line): the lines and arcs exactly (an arc of
radius R + 1.75 m), the offset spirals as clothoid chains within a measured
error. The car follows it along the
fastest speed profile within 4 m/s^2 (``speed_profile.limit``) with the
inverse law and LQR feedback.
"""

import pathlib
import tempfile

import matplotlib.pyplot as plt
from scenariogeneration import xodr

from lazyveh_ctrl import Vehicle, follow_road, opendrive, speed_profile
from lazyveh_ctrl.plotting.roads import plot_road_following

geometries = [xodr.Line(40.0), xodr.Spiral(0.0, 1 / 120, 40.0), xodr.Arc(1 / 120, 60.0),
              xodr.Spiral(1 / 120, -1 / 150, 50.0), xodr.Arc(-1 / 150, 40.0),
              xodr.Spiral(-1 / 150, 0.0, 40.0), xodr.Line(60.0)]
road_xml = xodr.create_road(geometries, id=1, left_lanes=1, right_lanes=1, lane_width=3.5)
network = xodr.OpenDrive("example")
network.add_road(road_xml)
network.adjust_roads_and_lanes()

with tempfile.TemporaryDirectory() as folder:
    path = pathlib.Path(folder) / "example.xodr"
    network.write_xml(str(path))
    imported = opendrive.read(path, lane_id=-1)

road = imported.road
for p in imported.pieces:
    how = "exact" if p.exact else f"{p.count} clothoids within {p.error:.1e} m"
    print(f"geometry[{p.geometry}] {p.kind:7s} s = {p.s:6.1f} .. {p.s_end:6.1f} m: {how}")
print(f"lane -1: {len(road.segments)} segments, {road.length:.2f} m, max error "
      f"{imported.max_error:.1e} m")

car = Vehicle.from_preset("chapter")
profile = speed_profile.limit(car, road, a_y_max=4.0, a_x_min=-3.0, a_x_max=2.0,
                              v_x_max=25.0)
run = follow_road(car, road, profile, law="inverse", feedback="lqr", a_y_max=4.0)
print(f"{run.duration:.2f} s at {profile.v_x.min():.2f} to {profile.v_x.max():.2f} m/s: "
      f"max |e| = {run.max_cross_track_error * 1e3:.2f} mm")
plot_road_following(run)
plt.show()
