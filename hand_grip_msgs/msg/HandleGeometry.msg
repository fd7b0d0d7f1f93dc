# A climbing-wall handle: a cuboid on the wall at the wall frame's origin.
# An empty preset with all sizes zero means the node's default handle.
# A named preset (config/handles.yaml) with all sizes zero uses the preset's sizes;
# non-zero sizes give a custom handle (preset must then be empty).

string preset
float64 width        # [m] along x_wall
float64 height       # [m] along y_wall
float64 depth        # [m] along z_wall: how far it sticks out of the wall
float64 inclination  # [rad] about x_wall; positive tilts the top face down and away (sloper)
