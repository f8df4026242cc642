"""The engine loop: the animation player, the scene graph and the world that runs them each frame."""
