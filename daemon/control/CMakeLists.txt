# control: the ZeroMQ ROUTER control socket (request checks and roles, completions, the loop).
polar_layer_library(control
  SOURCES
    charged_message.cpp
    completion.cpp
    control_server.cpp
    event_fd.cpp
    reply_budget.cpp
    reply_mailbox.cpp
    request_checks.cpp
    request_roles.cpp)
