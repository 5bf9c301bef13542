target_sources(rheo_core PRIVATE power_law_fit.cpp fit_rheology.cpp fit_columns.cpp cell_text.cpp
  format_fits.cpp fluctuations.cpp analysis_db.cpp gnuplot_script.cpp rheology_plot.cpp
  report.cpp report_data.cpp report_folder.cpp report_figure.cpp analysis_figures.cpp
  job_figures.cpp report_tables.cpp report_page.cpp reanalyze.cpp zhat_fit.cpp)
