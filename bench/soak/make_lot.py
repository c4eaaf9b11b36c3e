#!/usr/bin/env python3
"""Writes lots/soak-50.{graph,toml}: a lot where 50 e-puck robots (radius 3.7,
so 7.4 across) fit physically, for valet-bench soak and control.

The generated lots (lots/gen-*) space vertices 5-6.3 units apart, less than
one robot: cars on neighbouring spots would touch, and every car would read
its neighbours on IR. Here every distance is chosen against the robot's size
and its four front IR rays (+-18, +-45 degrees off the heading, from the rim):

  - three horizontal lanes (y = 17, 47, 77) joined by a spine at x = 7;
  - one lane vertex every 9 units (x = 17 .. 89), each with a parking spot
    9 units above and below it: 6 rows of 9 spots = 54 spots;
  - spots 9 apart side by side (1.6 units between parked robots). A car
    turning in place on its spot points one ray straight at its neighbour
    and reads 9 - 7.4 = 1.6, so the lot's IR threshold is 1 (seed-16's 4
    would see an obstruction there, stop mid-turn and never clear; the
    first 50-car runs with 2 shut the lot down that way). Passing or
    entering between parked cars reads them at 3.8 at the closest;
  - back-to-back spot rows 12 apart (4.6 units from rim to rim when parked);
  - spots 8 units from the bottom wall (the wall reads 4.3 from a spot);
  - vertex radius 1.5: a car turns toward its next vertex on entering a
    radius, so a small one keeps it close to the lanes (it cuts corners
    less near parked cars).

Usage (from the repository root):  bench/soak/make_lot.py lots/soak-50
"""
import sys

LANES_Y = [17.0, 47.0, 77.0]
SPINE_X = 7.0
XS = [17.0 + 9.0 * k for k in range(9)]
SPOT_OFFSET = 9.0


def main():
    base = sys.argv[1] if len(sys.argv) > 1 else "lots/soak-50"
    pos = []
    edges = set()

    def vertex(x, y):
        pos.append((x, y))
        return len(pos)

    def edge(a, b):
        edges.add((min(a, b), max(a, b)))

    parking = []
    junctions = []
    for y in LANES_Y:
        j = vertex(SPINE_X, y)
        junctions.append(j)
        prev = j
        for x in XS:
            lane = vertex(x, y)
            edge(prev, lane)
            prev = lane
            for dy in (-SPOT_OFFSET, SPOT_OFFSET):
                spot = vertex(x, y + dy)
                edge(lane, spot)
                parking.append(spot)
    for a, b in zip(junctions, junctions[1:]):
        edge(a, b)
    dropoff = vertex(SPINE_X, LANES_Y[0] - 9.0)
    edge(junctions[0], dropoff)
    pickup = vertex(SPINE_X, LANES_Y[-1] + 9.0)
    edge(junctions[-1], pickup)

    adj = {i: [] for i in range(1, len(pos) + 1)}
    for a, b in sorted(edges):
        adj[a].append(b)
        adj[b].append(a)
    with open(base + ".graph", "w") as g:
        g.write(f"{len(pos)}\n")
        for x, y in pos:
            g.write(f"{x:g};{y:g}\n")
        for i in range(1, len(pos) + 1):
            g.write(";".join(str(v) for v in [i] + sorted(adj[i])) + ";\n")
    name = base.rsplit("/", 1)[-1]
    spots = ", ".join(str(p) for p in sorted(parking))
    with open(base + ".toml", "w") as t:
        t.write(f"""# Written by bench/soak/make_lot.py ({name}): 54 parking spots sized for
# 50 e-puck robots; see that script for the geometry.
name = "{name}"
graph = "{name}.graph"

[roles]
dropoff = [{dropoff}]
pickup = [{pickup}]
parking = [{spots}]

[policy]
battery_low = 0.3
battery_charged = 0.9
obstruction_timeout_s = 10
heartbeat_timeout_s = 3
vertex_radius = 1.5
ir_obstruction_threshold = 1
max_wheel_speed = 20
one_way_lanes = false
""")
    print(f"make_lot: wrote {base}.graph and {base}.toml ({len(pos)} vertices, {len(edges)} edges, {len(parking)} parking spots)")


if __name__ == "__main__":
    main()
