# The paper's rigid cerebral vessel model (Jin, Song, Wang, section IV and Fig. 2): about 25 cm
# of vessel, one bifurcation, one aneurysm ("hemangioma"), four bends; the catheter moves from
# right to left. Task A follows the upper branch, task B the lower one.
#
# Coordinates: mm in the phantom's plane, x right, y down (as in the image). A child segment
# starts where its parent ends (the junction is added by the loader). Sides are as seen by the
# travelling wire: "right" is the traveller's right-hand side in the image.
#
# Geometry: the trunk (147 mm) bends up-left (bend 1), over a crest and down-left (bend 2) to
# the bifurcation; the upper branch (59 mm) turns up (bend 3), the lower one (57 mm) down
# (bend 4). Total centreline 264 mm; entry to either branch end about 205 mm.
phantom:
  name: paper_cerebral
  description: "rigid cerebral model of the paper: 1 bifurcation, apex aneurysm, 4 bends"
  view:
    origin_mm: [0.0, 20.0]   # plane point at the image's top-left corner
    size_mm: [170.0, 120.0]  # region fitted into every image (aspect kept)
  segments:
    - name: trunk            # the entry: the wire comes in at its first point
      radius_mm: 2.2         # an internal carotid artery of a silicone model: 4-5 mm wide
      points_mm: [[162, 78], [142, 78], [124, 67], [108, 52], [94, 46], [81, 53], [68, 68],
                  [54, 84], [40, 86]]
    - name: upper
      parent: trunk
      radius_mm: 1.7         # middle-cerebral-like branch: 3.4 mm wide
      points_mm: [[31, 80], [26, 68], [24, 56], [15, 46], [6, 42]]
    - name: lower
      parent: trunk
      radius_mm: 1.7
      points_mm: [[31, 93], [27, 104], [25, 115], [16, 124], [6, 127]]
  aneurysms:
    # At the bifurcation apex, where a wire that is turned to neither side ends up.
    - name: apex_aneurysm
      segment: trunk
      side: apex
      dome_radius_mm: 4.0      # an 8 mm (large) aneurysm, well visible
  routes:
    task_a: upper
    task_b: lower
