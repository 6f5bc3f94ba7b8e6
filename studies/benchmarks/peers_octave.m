## Octave side of studies/benchmarks/compare-peers (run by that script, not by hand):
##   octave-cli -q peers_octave.m DIR lsim
##       lsim(ss(A, zeros(n,1), eye(n), zeros(n,1)), zeros(K,1), t, x0) (control package; for
##       a continuous system lsim discretises with c2d 'foh', i.e. exp of an augmented matrix,
##       exact for the zero input), timed with tic/toc around lsim alone.
##   octave-cli -q peers_octave.m DIR ode15s TOL
##       ode15s (SUNDIALS IDA in Octave 7) with the constant sparse Jacobian A, output at t.
## Each prints one row "octave|METHOD|TOL|wall s|relative error|note", the relative error
## being max_k ||x_k - xref_k||_inf / max_k ||xref_k||_inf against DIR/reference.f64.
1;

function [A, x0, t] = load_system (d)
  fid = fopen (fullfile (d, "A.mtx"), "r");
  line = fgetl (fid);
  while (ischar (line) && (isempty (line) || line(1) == "%"))
    line = fgetl (fid);
  endwhile
  sz = sscanf (line, "%d");
  T = fscanf (fid, "%f", [3, sz(3)]);
  fclose (fid);
  A = sparse (T(1,:), T(2,:), T(3,:), sz(1), sz(2));
  x0 = load ("-ascii", fullfile (d, "x0.txt"));
  t = load ("-ascii", fullfile (d, "times.txt"));
endfunction

function R = load_reference (d, K, n)
  fid = fopen (fullfile (d, "reference.f64"), "r");
  R = fread (fid, [n, K], "double", 0, "ieee-le").';
  fclose (fid);
endfunction

function e = relative_error (X, R)
  e = max (max (abs (X - R), [], 2)) / max (max (abs (R), [], 2));
endfunction

args = argv ();
if (numel (args) < 2)
  error ("usage: peers_octave.m DIR lsim | DIR ode15s TOL");
endif
d = args{1};
what = args{2};
[A, x0, t] = load_system (d);
n = rows (A);
K = numel (t);
R = load_reference (d, K, n);

switch (what)
  case "lsim"
    try
      pkg load control
    catch
      error ("the Octave control package is missing: 'scripts/bootstrap --bench' installs octave-control");
    end_try_catch
    sys = ss (full (A), zeros (n, 1), eye (n), zeros (n, 1));
    tic;
    [y, tt, x] = lsim (sys, zeros (K, 1), t, x0);
    wall = toc;
    printf ("octave|lsim (c2d foh + expm, dense)|exact|%.3g|%.3g|control %s; y = x (C = I): %.3g\n", wall,
            relative_error (x, R), ver ("control").Version, relative_error (y, R));
  case "ode15s"
    tol = str2double (args{3});
    opts = odeset ("RelTol", tol, "AbsTol", tol, "Jacobian", A);
    f = @(tk, x) A * x;
    try
      tic;
      [tt, x] = ode15s (f, t, x0, opts);
      wall = toc;
      if (rows (x) != K)
        printf ("octave|ode15s (sparse Jacobian)|%g|%.3g|failed|%d of %d outputs\n", tol, wall, rows (x), K);
      else
        printf ("octave|ode15s (sparse Jacobian)|%g|%.3g|%.3g|Octave %s (SUNDIALS IDA)\n", tol, wall,
                relative_error (x, R), OCTAVE_VERSION);
      endif
    catch err
      printf ("octave|ode15s (sparse Jacobian)|%g|-|failed|%s\n", tol, strrep (err.message, "|", "/"));
    end_try_catch
  otherwise
    error ("unknown mode '%s'", what);
endswitch
