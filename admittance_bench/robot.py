"""Names of the Baxter model that every layer uses: the arms' joints, in the model's order."""

RIGHT_ARM = ("right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2")
LEFT_ARM = tuple(name.replace("right_", "left_") for name in RIGHT_ARM)
