# Hand model geometry and mass properties (simcore). SI units: m, kg, kg*m^2.
# Sources:
#   [paper]  Orzechowski, Hamalainen & Mikkola 2020, section 2 text (palm) and Table 1 (phalanxes).
#   [est]    estimate; the derivation is given next to the number.
# Mass note: Table 1 masses are capsules of density 1000 kg/m^3; with the palm they sum to
# 0.700 kg although the paper's text says "about 450 g". We follow Table 1 (docs/design.md).

# Which hand: the layout below is a right hand (docs/design.md: palm frame x = y x z, thumb on +x);
# "left" is its mirror image through the palm's y-z plane (thumb on -x), joint angles meaning the same.
hand: right

palm:
  height: 0.1046          # m along y_palm; [paper] cuboid 104.6 x 88.7 x 40 mm
  width: 0.0887           # m along x_palm; [paper]
  depth: 0.040            # m along z_palm; [paper]
  mass: 0.3714            # kg; [paper] 371.4 g
  inertia_reference: {height_axis: 293.2e-6, width_axis: 388.4e-6, depth_axis: 582.5e-6}   # kg m^2 about y, x, z; [paper], = the solid box's m(a^2+b^2)/12 within 0.1 %

# [paper] Table 1: h_c length of the cylindrical part, r_c radius, m_c mass, I_h inertia about the
# long axis, I_r about a perpendicular axis through the centre (m, kg, kg m^2).
use_table1_inertia: true   # [paper] Table 1's m_c, I_h, I_r as given (its I_r is ~35 % above a solid capsule's, I_h within 1 %); false: the geometric values
phalanxes:
  index_1:  {h_c: 0.0555, r_c: 0.012, m_c: 0.0323, I_h: 2.22e-6,  I_r: 20.70e-6}
  index_2:  {h_c: 0.0339, r_c: 0.012, m_c: 0.0226, I_h: 1.52e-6,  I_r: 7.71e-6}
  index_3:  {h_c: 0.0250, r_c: 0.012, m_c: 0.0185, I_h: 1.23e-6,  I_r: 4.49e-6}
  middle_1: {h_c: 0.0579, r_c: 0.012, m_c: 0.0334, I_h: 2.30e-6,  I_r: 22.70e-6}
  middle_2: {h_c: 0.0371, r_c: 0.012, m_c: 0.0240, I_h: 1.63e-6,  I_r: 9.15e-6}
  middle_3: {h_c: 0.0230, r_c: 0.012, m_c: 0.0176, I_h: 1.17e-6,  I_r: 3.91e-6}
  ring_1:   {h_c: 0.0545, r_c: 0.011, m_c: 0.0263, I_h: 1.52e-6,  I_r: 15.50e-6}
  ring_2:   {h_c: 0.0371, r_c: 0.011, m_c: 0.0197, I_h: 1.12e-6,  I_r: 7.02e-6}
  ring_3:   {h_c: 0.0200, r_c: 0.011, m_c: 0.0132, I_h: 0.73e-6,  I_r: 2.33e-6}
  little_1: {h_c: 0.0368, r_c: 0.010, m_c: 0.0157, I_h: 0.745e-6, I_r: 5.17e-6}   # Table 1 "Pinkie"
  little_2: {h_c: 0.0281, r_c: 0.010, m_c: 0.0130, I_h: 0.609e-6, I_r: 3.07e-6}
  little_3: {h_c: 0.0290, r_c: 0.010, m_c: 0.0133, I_h: 0.623e-6, I_r: 3.25e-6}
  thumb_1:  {h_c: 0.0451, r_c: 0.012, m_c: 0.0277, I_h: 1.89e-6,  I_r: 13.50e-6}
  thumb_2:  {h_c: 0.0518, r_c: 0.012, m_c: 0.0307, I_h: 2.10e-6,  I_r: 17.90e-6}
  thumb_3:  {h_c: 0.0296, r_c: 0.012, m_c: 0.0206, I_h: 1.38e-6,  I_r: 6.01e-6}

# Joint layout, palm frame at zero angles (fingers straight along +y_palm): each capsule runs h_c
# from its proximal joint, the next joint at the cylinder's end, so neighbours overlap by their end
# spheres (paper Fig. 1: "the phalanx capsules overlap to avoid hooking").
layout:
  finger_base_x: {index: 0.0345, middle: 0.0095, ring: -0.0145, little: -0.0365}   # m, MCP anchors on the palm's distal edge; [est] Table 1's 24+24+22+20 mm fingers side by side, 1 mm apart, index on +x
  finger_base_z: 0.0      # m; [est] the MCP anchors in the palm mid-plane
  finger_axis: [1.0, 0.0, 0.0]   # [est] finger hinges about +x_palm: positive flexion curls the fingers palmar (+y into +z)
  thumb_cmc_anchor: [0.030, -0.035, 0.010]   # m; [est] the CMC universal joint on the radial (+x) side near the wrist, slightly palmar
  thumb_direction: [0.6, 0.8, 0.0]   # [est] the thumb at zero angles: in the palm plane, 37 deg from +y towards +x
  thumb_cmc_flex_axis: [0.0, 0.0, 1.0]   # [est] +z_palm: flexion sweeps the thumb across the palm towards the fingers
  thumb_cmc_abd_axis: [0.8, -0.6, 0.0]   # [est] thumb_direction x z_palm: abduction lifts the thumb palmar, out of the palm plane
  thumb_flex_axis: [0.5657, -0.4243, 0.7071]   # [est] thumb MCP/IP axis between the two: the thumb curls palmar and ulnar
