# The clients' transport module: token file and flag checks (unit).
if(NOT TARGET valet_transport)
  return()
endif()

valet_add_test(NAME transport_unit_test LABEL unit
  SOURCES operator_token_test.cc client_channel_test.cc
  LIBS valet_transport)
