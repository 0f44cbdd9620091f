#pragma once

namespace fas {

// "fas 0.1.0": the version the CLI prints and the asset's generator string carries.
const char* versionString();

}  // namespace fas
