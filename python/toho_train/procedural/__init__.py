"""The procedural motion data set (docs/TRAINING.md): a person walks up to an object on a table,
grasps it with the right hand and carries out a task, on the engine's procedural body. Every
motion is made by inverse kinematics on the body's own skeleton, so the object stays rigidly
in the hand and the feet stay planted; a sequence is a pure function of (seed, index)."""
