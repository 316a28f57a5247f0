# dbc layer: signal databases (DBC files), the signal codec, bus load and the
# mapping of DBC signals to model quantities. Knows nothing of frames' transport
# (can/) or of the physics (model/): of model/ it uses only the unit table (units.h, airbrake_units).
add_library(airbrake_dbc STATIC dbc_parse.c dbc_codec.c dbc_map.c j1939_xbr.c)
target_include_directories(airbrake_dbc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(airbrake_dbc PUBLIC airbrake_units m)   # model/units.h only
