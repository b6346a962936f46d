# A variant of the paper's model with the aneurysm on the outer wall of the trunk's second bend
# instead of at the apex: a wire whose J tip points squarely to the outer side there (the
# traveller's right, i.e. up; rotation near 0 deg, the default) while it passes the neck goes
# into the dome, so the operator turns it away before the crest; a wire turned to neither side
# at the bifurcation runs against the carina (a wall contact). Same coordinates and conventions as paper_cerebral.yaml.
phantom:
  name: sidewall_aneurysm
  description: "paper-like model with a side-wall aneurysm at the trunk's crest, carina at the bifurcation"
  view:
    origin_mm: [0.0, 20.0]
    size_mm: [170.0, 120.0]
  segments:
    - name: trunk
      radius_mm: 2.2
      points_mm: [[162, 78], [142, 78], [124, 67], [108, 52], [94, 46], [81, 53], [68, 68],
                  [54, 84], [40, 86]]
    - name: upper
      parent: trunk
      radius_mm: 1.7
      points_mm: [[31, 80], [26, 68], [24, 56], [15, 46], [6, 42]]
    - name: lower
      parent: trunk
      radius_mm: 1.7
      points_mm: [[31, 93], [27, 104], [25, 115], [16, 124], [6, 127]]
  aneurysms:
    - name: crest_aneurysm
      segment: trunk
      side: right            # travelling left over the crest, the right-hand side is up
      at_mm: 72.0            # arc length from the entry to the neck's centre
      dome_radius_mm: 3.5
  routes:
    task_a: upper
    task_b: lower
