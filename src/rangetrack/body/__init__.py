"""The body: skeleton topology, the prototypical capsule model, the partial-pose library."""
