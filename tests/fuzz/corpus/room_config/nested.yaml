editor: [1, 2]
tracker: {num_particles: 1e9, color_space: lab}
mouse: {gain: .nan}
