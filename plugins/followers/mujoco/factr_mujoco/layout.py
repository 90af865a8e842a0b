"""Scene layout constants shared by configs (validation) and the scene builder. No imports: configs use it."""

TABLE_X = (-0.3, 1.2)  # m, extent of the table top (the plane z = 0)
TABLE_Y = (-0.9, 0.9)
