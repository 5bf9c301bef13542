# campaign: reading, validation (diagnostics, states, layering, mu_ext), expansion into jobs,
# job identity, plan summary.
target_sources(rheo_core PRIVATE
  campaign.cpp
  campaign_reading.cpp
  campaign_diagnostics.cpp
  campaign_states.cpp
  campaign_layers.cpp
  campaign_mu_ext.cpp
  campaign_expansion.cpp
  backend_settings.cpp
  schema_issues.cpp
  identity.cpp
  plan_summary.cpp
)
# A custom command's output only gets a build rule for targets of the directory that declares
# it, so the embedded schema is compiled by an object library here and linked into rheo_core.
add_library(rheo_campaign_schema OBJECT)
rheo_embed_text(rheo_campaign_schema campaign_schema ${PROJECT_SOURCE_DIR}/schemas/campaign.schema.json)
target_sources(rheo_core PRIVATE $<TARGET_OBJECTS:rheo_campaign_schema>)
