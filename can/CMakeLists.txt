# can layer: moves CAN frames (SocketCAN, candump logs). Knows nothing of the physics.
# Each part of the layer lives in its own can/*.cmake fragment, included here.
file(GLOB _can_parts ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(SORT _can_parts)
foreach(_p ${_can_parts})
  include(${_p})
endforeach()
