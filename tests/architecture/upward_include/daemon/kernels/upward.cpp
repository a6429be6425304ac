// Fixture of tests/architecture: one allowed include and one upward include.
#include "core/image_stub.h"
#include "demosaic/demosaicer.h"
