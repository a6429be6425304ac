#pragma once
// Fixture of tests/architecture: a core header (allowed to be included from above).
