# model layer: the physics. Knows nothing of CAN, sockets or files beyond vehicle parameter text.
