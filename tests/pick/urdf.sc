/* The kitchen's blocks and a cube from a URDF file (world: tests/pick/kitchen_urdf.toml):
 * the cube goes into the sink. */
sort block = {a, b, c}.
sort pose = {a0, table_1, table_2, table_3, sink_1, stove_1}.
include "../../examples/kitchen/kitchen_domain.sc".
pose_on(a0, table).  pose_on(table_1, table).  pose_on(table_2, table).
pose_on(table_3, table).  pose_on(sink_1, sink).  pose_on(stove_1, stove).
initially at(a, a0).
initially at(b, stove_1).
initially at(c, table_2).
goal at(c, sink_1).
